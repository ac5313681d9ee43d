//! TODO: tangent (being written).
