//! glory-format's integration tests, one binary. The first modules were once test files of their
//! own; `common` holds what the others share, and the modules of corrupted variants (container,
//! framing, body_rules, key_rules, negative_zero, grids, definitions) each list files that glory
//! must classify as SPEC.md says, which `python_reader` also hands to the Python reader.

mod codec;
mod corruption;
mod golden;
mod interp;
mod key;
mod python_reader;
mod spec;

mod body_rules;
mod common;
mod container;
mod definitions;
mod framing;
mod grids;
mod key_rules;
mod negative_zero;
