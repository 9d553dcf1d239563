//! The `kneader` binary: see `kneader --help`.

fn main() {
    if let Err(e) = kneader::cli::main() {
        // A result written but not to be trusted: its own last line and exit code.
        if let Some(u) = e.downcast_ref::<kneader::cli::exit::Untrusted>() {
            eprintln!("kneader: {u}");
            std::process::exit(u.code);
        }
        // One line naming what was wrong; the cause chain joined with ": ".
        let msg: Vec<String> = e.chain().map(|c| c.to_string()).collect();
        eprintln!("kneader: error: {}", msg.join(": "));
        std::process::exit(1);
    }
}
