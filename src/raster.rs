//! TODO: raster (being written).
