//! The algorithms, one per file. Each reads a model and writes its scratch data.
pub mod arm_terms;
pub mod closed_chain;
pub(crate) mod closed_chain_fixed;
pub(crate) mod closed_chain_planar3;
pub mod coriolis;
pub mod crba;
pub mod forward_kinematics;
pub mod grasp_map;
pub mod gravity;
pub mod inverse_kinematics;
pub mod jacobian;
pub mod jacobian_derivative;
pub mod reduced_model;
pub mod rnea;
pub mod sr_inverse;
