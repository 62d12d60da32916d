//! The link supervisor over real ptys (written in the next step).
