//! The fuzz targets: one file each, listed in [`ALL`]. A new target is a file `my_target.rs`
//! defining `pub const TARGET: Target` and two lines here (`pub mod my_target;` and its entry
//! in [`ALL`]); its seed corpus goes in `corpus/my_target/`.
use crate::Target;

pub mod scenario;
pub mod sweep_range;
pub mod udp_datagram;
pub mod udp_payload;
pub mod urdf;

/// Every target.
pub const ALL: &[&Target] = &[
    &scenario::TARGET,
    &sweep_range::TARGET,
    &udp_datagram::TARGET,
    &udp_payload::TARGET,
    &urdf::TARGET,
];

/// A target by name.
pub fn by_name(name: &str) -> Option<&'static Target> {
    ALL.iter().copied().find(|t| t.name == name)
}
