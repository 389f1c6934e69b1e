//! A window of an image, rendered alone with the pixels of the whole image's render, so
//! that machines can share one image.

use super::RenderSettings;
use crate::{Result, SceneError};

/// A window of a `settings.width` x `settings.height` image: `width` x `height` pixels
/// from pixel (`x`, `y`), the top left being (0, 0). Rendered alone
/// ([`cpu::render_region`](crate::cpu::render_region),
/// [`Renderer::render_region`](crate::gpu::Renderer::render_region)), its pixels are the
/// whole image's there, bit for bit: the same rays and the same tile lists. So windows
/// rendered on different machines, or by different processes, paste into the image.
///
/// ```
/// use sdfmarch::scene::{Region, RenderSettings};
///
/// let settings = RenderSettings { width: 640, height: 480, ..RenderSettings::default() };
/// let bottom: Region = "0,240,640,240".parse()?;
/// assert!(bottom.check(&settings).is_ok());
/// assert!(Region { x: 600, y: 0, width: 64, height: 64 }.check(&settings).is_err());
/// # Ok::<(), sdfmarch::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Region {
    /// The window's first column.
    pub x: u32,
    /// Its first row.
    pub y: u32,
    /// Its width in pixels.
    pub width: u32,
    /// Its height in pixels.
    pub height: u32,
}

impl Region {
    /// The whole image of `settings`.
    pub fn whole(settings: &RenderSettings) -> Region {
        Region { x: 0, y: 0, width: settings.width, height: settings.height }
    }

    /// Whether it is the whole image of `settings`.
    pub fn is_whole(&self, settings: &RenderSettings) -> bool {
        *self == Region::whole(settings)
    }

    /// The number of its pixels.
    pub fn pixels(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// Checks that it holds a pixel and lies inside the image of `settings`.
    pub fn check(&self, settings: &RenderSettings) -> Result<()> {
        let bad = |reason: String| Err(SceneError::InvalidSetting { field: "region".into(), reason }.into());
        if self.width == 0 || self.height == 0 {
            return bad(format!("of {} x {} pixels is empty", self.width, self.height));
        }
        let ends = [self.x as u64 + self.width as u64, self.y as u64 + self.height as u64];
        if ends[0] > settings.width as u64 || ends[1] > settings.height as u64 {
            return bad(format!(
                "of {} x {} from pixel ({}, {}) passes the {} x {} image",
                self.width, self.height, self.x, self.y, settings.width, settings.height
            ));
        }
        Ok(())
    }
}

impl std::str::FromStr for Region {
    type Err = crate::Error;

    /// `X,Y,W,H`: the first column and row, then the width and height.
    fn from_str(s: &str) -> Result<Region> {
        let bad = || SceneError::InvalidSetting {
            field: "region".into(),
            reason: format!(
                "must be X,Y,W,H (four whole numbers, the first column and row, the width and height), not {s:?}"
            ),
        };
        let parts: Vec<u32> =
            s.split(',').map(|p| p.trim().parse()).collect::<std::result::Result<_, _>>().map_err(|_| bad())?;
        match parts[..] {
            [x, y, width, height] => Ok(Region { x, y, width, height }),
            _ => Err(bad().into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Region;
    use crate::scene::RenderSettings;

    /// Four numbers parse in the order column, row, width, height; anything else is
    /// refused naming the field; a window is checked against the image's edges, each
    /// edge exactly.
    #[test]
    fn regions_parse_and_are_checked_against_the_image() {
        let r: Region = " 3, 5,7 ,11".parse().unwrap();
        assert_eq!(r, Region { x: 3, y: 5, width: 7, height: 11 });
        for bad in ["1,2,3", "1,2,3,4,5", "1,2,-3,4", "a,b,c,d", ""] {
            let e = bad.parse::<Region>().unwrap_err().to_string();
            assert!(e.starts_with("region must be X,Y,W,H"), "{bad:?}: {e}");
        }
        let s = RenderSettings { width: 10, height: 20, ..RenderSettings::default() };
        assert!(Region { x: 3, y: 5, width: 7, height: 15 }.check(&s).is_ok());
        assert!(Region { x: 4, y: 5, width: 7, height: 15 }.check(&s).is_err());
        assert!(Region { x: 3, y: 6, width: 7, height: 15 }.check(&s).is_err());
        assert!(Region { x: 0, y: 0, width: 0, height: 1 }.check(&s).is_err());
        assert!(Region { x: u32::MAX, y: 0, width: 2, height: 1 }.check(&s).is_err());
        assert!(Region::whole(&s).is_whole(&s) && Region::whole(&s).check(&s).is_ok());
    }
}
