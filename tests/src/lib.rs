//! Cross-crate end-to-end tests of the ROSI framework; the tests live in `tests/tests/`.
