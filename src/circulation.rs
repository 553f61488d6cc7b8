//! Closed-loop lumped circulation (placeholder, being written).
