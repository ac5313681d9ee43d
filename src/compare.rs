//! TODO: compare (being written).
