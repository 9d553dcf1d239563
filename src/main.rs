//! The `kneader` binary: see `kneader --help`.

fn main() {
    if let Err(e) = kneader::cli::main() {
        // One line naming what was wrong; the cause chain joined with ": ".
        let msg: Vec<String> = e.chain().map(|c| c.to_string()).collect();
        eprintln!("kneader: error: {}", msg.join(": "));
        std::process::exit(1);
    }
}
