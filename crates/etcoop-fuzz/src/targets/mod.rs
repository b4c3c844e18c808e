//! The fuzz targets: one file each, listed in [`ALL`]. A new target (e.g. the UDP frame decoder
//! of the deployment) is a file `my_target.rs` defining `pub const TARGET: Target` and two
//! lines here (`pub mod my_target;` and its entry in [`ALL`]); its seed corpus goes in
//! `corpus/my_target/`.
use crate::Target;

pub mod scenario;
pub mod sweep_range;

/// Every target.
pub const ALL: &[&Target] = &[&scenario::TARGET, &sweep_range::TARGET];

/// A target by name.
pub fn by_name(name: &str) -> Option<&'static Target> {
    ALL.iter().copied().find(|t| t.name == name)
}
