//! Border modes: how filters read pixels outside the image. Same names and behaviour as
//! OpenCV's `BORDER_*`; OpenCV's default, [`Border::Reflect101`], is gpucv's too.

/// How pixels outside the image are extrapolated.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Border {
    /// `iiiiii|abcdefgh|iiiiiii`: a constant value (every channel), as `BORDER_CONSTANT`.
    Constant(f32),
    /// `aaaaaa|abcdefgh|hhhhhhh`, as `BORDER_REPLICATE`.
    Replicate,
    /// `fedcba|abcdefgh|hgfedcb`, as `BORDER_REFLECT`.
    Reflect,
    /// `cdefgh|abcdefgh|abcdefg`, as `BORDER_WRAP`.
    Wrap,
    /// `gfedcb|abcdefgh|gfedcba`, as `BORDER_REFLECT_101` (`BORDER_DEFAULT`).
    #[default]
    Reflect101,
}

impl Border {
    /// The code the kernels use (`shaders/shared/border.wgsl`, equal to OpenCV's).
    pub(crate) fn code(self) -> u32 {
        match self {
            Border::Constant(_) => 0,
            Border::Replicate => 1,
            Border::Reflect => 2,
            Border::Wrap => 3,
            Border::Reflect101 => 4,
        }
    }

    pub(crate) fn value(self) -> [f32; 4] {
        match self {
            Border::Constant(v) => [v; 4],
            _ => [0.0; 4],
        }
    }

    /// Parses `constant[:V]`, `replicate`, `reflect`, `wrap`, `reflect101` (also `default`).
    pub fn parse(s: &str) -> Option<Border> {
        let s = s.to_ascii_lowercase();
        if let Some(v) = s.strip_prefix("constant:") {
            return v.parse().ok().map(Border::Constant);
        }
        Some(match s.as_str() {
            "constant" => Border::Constant(0.0),
            "replicate" => Border::Replicate,
            "reflect" => Border::Reflect,
            "wrap" => Border::Wrap,
            "reflect101" | "reflect-101" | "reflect_101" | "default" => Border::Reflect101,
            _ => return None,
        })
    }

    /// The source index that coordinate `p` reads on an axis of `len` pixels, or `None` for
    /// the constant border. The host twin of `border_index` in `shaders/shared/border.wgsl`.
    pub fn index(self, p: i64, len: i64) -> Option<i64> {
        if (0..len).contains(&p) {
            return Some(p);
        }
        match self {
            Border::Constant(_) => None,
            Border::Replicate => Some(p.clamp(0, len - 1)),
            Border::Reflect => {
                let period = 2 * len;
                let q = p.rem_euclid(period);
                Some(if q >= len { period - 1 - q } else { q })
            }
            Border::Wrap => Some(p.rem_euclid(len)),
            Border::Reflect101 => {
                if len == 1 {
                    return Some(0);
                }
                let period = 2 * (len - 1);
                let q = p.rem_euclid(period);
                Some(if q >= len { period - q } else { q })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Border;

    /// OpenCV's documented examples for an 8-pixel row `abcdefgh`.
    #[test]
    fn matches_opencv_border_diagrams() {
        let row = |b: Border| -> String {
            (-6..14)
                .map(|p| match b.index(p, 8) {
                    Some(i) => (b'a' + i as u8) as char,
                    None => 'i',
                })
                .collect()
        };
        assert_eq!(row(Border::Replicate), "aaaaaaabcdefghhhhhhh");
        assert_eq!(row(Border::Reflect), "fedcbaabcdefghhgfedc");
        assert_eq!(row(Border::Wrap), "cdefghabcdefghabcdef");
        assert_eq!(row(Border::Reflect101), "gfedcbabcdefghgfedcb");
        assert_eq!(row(Border::Constant(0.0)), "iiiiiiabcdefghiiiiii");
    }
}
