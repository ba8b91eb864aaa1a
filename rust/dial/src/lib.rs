//! Dial's rendering core: "Progressive Point-Light-Based Global Illumination"
//! (Dammertz, Keller, Lensch). Pure Rust, no Python: the binding crate
//! (`rust/dial-py`) converts arrays into a [`SceneDesc`] and drives a [`Session`].
//!
//! Data flow: [`SceneDesc`] (plain owned arrays) → [`Scene::build`] (BVH,
//! emitter distribution, materials) → [`Session`] (render thread running passes
//! of an [`integrator`]) → [`Film`] (running average of the passes).

pub mod accel;
pub mod camera;
pub mod emitter;
pub mod error;
pub mod film;
pub mod integrator;
pub mod limits;
pub mod material;
pub mod math;
pub mod ray;
pub mod scene;
pub mod session;
pub mod settings;
pub mod spectral;
#[cfg(any(test, feature = "testing"))]
pub mod testing;
pub mod texture;

pub use camera::{ApertureDesc, Border, Camera, CameraDesc, Projection};
pub use emitter::{LightDesc, LightShape};
pub use error::DialError;
pub use film::Film;
pub use integrator::ppgi::DialSettings;
pub use integrator::IntegratorKind;
pub use material::{Component, Layer, LayerKind, Material};
pub use scene::{Scene, SceneDesc, SceneShared};
pub use session::{RenderSettings, Session, SessionStats};
