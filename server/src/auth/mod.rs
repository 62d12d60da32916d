//! Who is asking: password hashing, login-session tokens and cookies, the `CurrentUser` /
//! `Operator` extractors, the instrument control holder, and the first operator.

pub mod password;
pub mod token;
