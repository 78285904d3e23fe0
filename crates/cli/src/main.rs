//! The `quadfit` command.
fn main() {}
