//! Loam render.
