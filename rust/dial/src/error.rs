//! The one error type of the core; the binding maps each variant to a Python exception.
use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub enum DialError {
    /// The scene description is malformed (shape, index range, non-finite value...).
    InvalidScene(String),
    /// A render setting is out of range or unknown.
    InvalidSettings(String),
    /// The render thread panicked; the message is the panic payload.
    Internal(String),
}

impl fmt::Display for DialError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DialError::InvalidScene(m) => write!(f, "invalid scene: {m}"),
            DialError::InvalidSettings(m) => write!(f, "invalid settings: {m}"),
            DialError::Internal(m) => write!(f, "internal error: {m}"),
        }
    }
}

impl std::error::Error for DialError {}

pub type Result<T> = std::result::Result<T, DialError>;
