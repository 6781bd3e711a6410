//! Pure force laws and wall kinematics. Inputs are overlaps, rates and
//! coefficients; nothing here knows about particles or the step.
pub mod contact;
pub mod drive;
pub mod hard;
pub mod walls;

pub use contact::{ContactCoeffs, normal_force_stepped};
pub use drive::{Drive, PlateState};
