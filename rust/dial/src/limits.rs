//! The input Dial accepts: magnitudes beyond which the scene builder refuses a scene with a
//! message rather than render infinities. Below scene, camera and emitters, which all check them.

/// Largest coordinate magnitude accepted, metres.
pub const MAX_COORDINATE: f32 = 1e17;

/// Largest light power accepted (W per channel; W/m² for a sun): absurd already
/// (tests/test_bad_input.py renders a 1e30 W lamp), but far enough below f32::MAX for an
/// estimate's divisions by pdfs and squared distances; a light of 3.4e38 W made infinite pixels.
pub const MAX_LIGHT_POWER: f32 = 1e30;
