//! `kneader experiment --preset limit`: the quasi-static plateau study (not yet implemented).

use anyhow::{Result, bail};

/// Run the limit study.
pub fn run_cli(_a: &crate::cli::experiment::Args) -> Result<()> {
    bail!(
        "preset 'limit' (quasi-static plateau study) is not implemented yet; see notes/kneading.md for the manual study commands"
    )
}
