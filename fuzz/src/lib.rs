//! The harness functions behind the fuzz targets: one `pub fn` per parser
//! that feeds it arbitrary bytes and must never panic. The replay test
//! (`apps/rheodisk/tests/fuzz_corpus.rs`) includes the same `harness.rs`.

// The fit inputs are read by private functions of the program; the module
// is compiled here as it is in the program.
#[allow(dead_code)]
#[path = "../../apps/rheodisk/src/fit.rs"]
mod fit;
pub mod harness;
