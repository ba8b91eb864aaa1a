//! Textures: material inputs that vary over a surface. `image` holds an image texture and its
//! filtered lookups; `program` the small node graph (mapping, maths, mixing, ramps) that turns
//! texture coordinates and images into the value of a BSDF input at a shading point.
pub mod image;
pub mod program;

pub use image::{Extension, Image, Interpolation, Texels};
pub use program::{Op, Program, ShadingInputs, Value};
