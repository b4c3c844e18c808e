//! The spatial algorithms, one per file. Each reads a model and writes its scratch data.
pub mod arm_terms;
pub mod closed_chain;
pub mod coriolis;
pub mod crba;
pub mod forward_kinematics;
pub mod grasp_map;
pub mod gravity;
pub mod inverse_kinematics;
pub mod jacobian;
pub mod jacobian_derivative;
pub mod reduced_model;
pub mod regressor;
pub mod rnea;
