//! TODO: revolve (being written).
