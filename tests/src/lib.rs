//! Helpers for the black-box tests: start the real `taratura` binary, find tools.
