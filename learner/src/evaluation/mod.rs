//! The paper's evaluation (issue 5, in progress): for now the decision
//! metrics of Tables 2 and 3 ([`confusion`]).

pub mod confusion;

pub use confusion::{Confusion, OneVsRest};
