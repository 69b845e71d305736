//! glory-format's integration tests, one binary: each module was once its own test file.

mod codec;
mod corruption;
mod golden;
mod interp;
mod key;
mod python_reader;
mod spec;
