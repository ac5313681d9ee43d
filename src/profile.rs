//! TODO: profile (being written).
