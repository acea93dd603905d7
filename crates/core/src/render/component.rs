//! Which light paths an image holds, split by path length as Mitsuba 3 counts it
//! (`max_depth`): a path of k *segments* runs camera → k − 1 scattering vertices → emitter
//! (1: emitters seen directly; 2: direct light).
//!
//! | component | paths | Mitsuba 3 equivalent |
//! |---|---|---|
//! | `all` | every length | `path` with `max_depth` = -1 |
//! | `direct` | 1 and 2 segments: emission seen, and direct light at the first vertex (next-event estimation plus the emission its BSDF sample finds, MIS-weighted) | `path` with `max_depth` = 2 (`direct`) |
//! | `indirect` | 3 segments and more: everything else, including light reflected in a mirror onto a diffuse surface and every cache's or photon map's indirect estimate | the `all` image minus the `direct` one |
//!
//! Every integrator honours it (`--component`). With one seed, the `direct` and `indirect`
//! images add up to the `all` image: each estimator draws the same random numbers whatever
//! the component and only leaves out the other component's terms. The `indirect` image is
//! what the paper's comparison is about (Arikan et al. 2005 time the indirect computation,
//! not the direct light every method shares), so `parallax bench --component indirect`
//! measures the methods on it.
//!
//! Counted as the integrators count vertices: a contribution found at a ray hit after
//! `vertices` scattering vertices (0 for the camera ray) has `vertices + 1` segments; a
//! light sample taken at the `vertices`-th vertex also has `vertices + 1`. Masked surfaces
//! passed through are not vertices (Mitsuba counts its `mask`'s null lobe as one, so
//! scenes with masks split at a different place there).

use std::fmt;
use std::str::FromStr;

/// The light paths an image holds (module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Component {
    #[default]
    All,
    Direct,
    Indirect,
}

/// Longest path of the direct component, in segments.
pub const DIRECT_SEGMENTS: u32 = 2;

impl Component {
    pub const NAMES: [&'static str; 3] = ["all", "direct", "indirect"];

    /// Whether paths of `segments` segments belong to this component.
    #[inline]
    pub fn keeps(self, segments: u32) -> bool {
        match self {
            Component::All => true,
            Component::Direct => segments <= DIRECT_SEGMENTS,
            Component::Indirect => segments > DIRECT_SEGMENTS,
        }
    }

    /// 1 if paths of `segments` segments belong to this component, else 0: a factor for
    /// contributions that are computed either way (so the random numbers stay aligned).
    #[inline]
    pub fn weight(self, segments: u32) -> f32 {
        if self.keeps(segments) {
            1.0
        } else {
            0.0
        }
    }

    /// Whether any path of more than `segments` segments belongs to this component, i.e.
    /// whether a path that has `segments` so far is worth continuing.
    #[inline]
    pub fn keeps_longer_than(self, segments: u32) -> bool {
        match self {
            Component::All | Component::Indirect => true,
            Component::Direct => segments < DIRECT_SEGMENTS,
        }
    }

    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

impl fmt::Display for Component {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Component {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "all" => Ok(Component::All),
            "direct" => Ok(Component::Direct),
            "indirect" => Ok(Component::Indirect),
            other => Err(format!("unknown component `{other}` (use {})", Self::NAMES.join(", "))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direct_and_indirect_split_every_length_once() {
        for segments in 1..10 {
            assert!(Component::All.keeps(segments));
            assert_ne!(Component::Direct.keeps(segments), Component::Indirect.keeps(segments), "{segments}");
        }
        assert!(Component::Direct.keeps(1) && Component::Direct.keeps(2) && !Component::Direct.keeps(3));
        assert!(!Component::Direct.keeps_longer_than(2) && Component::Direct.keeps_longer_than(1));
        assert!(Component::Indirect.keeps_longer_than(2));
    }

    #[test]
    fn names_round_trip() {
        for name in Component::NAMES {
            assert_eq!(name.parse::<Component>().unwrap().to_string(), name);
        }
        assert!("both".parse::<Component>().unwrap_err().contains("all, direct, indirect"));
    }
}
