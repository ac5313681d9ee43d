//! TODO: scene (being written).
