//! Quasi-1D arterial segment (placeholder, being written).
