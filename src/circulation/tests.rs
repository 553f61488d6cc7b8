//! Unit tests of the circulation model.
