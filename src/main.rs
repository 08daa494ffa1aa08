//! shoal runner (placeholder).
fn main() {}
