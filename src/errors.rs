//! What the library's typed errors share: printing one with its causes.

/// `e` and its causes, joined with ": ", as the binary prints an error (`src/main.rs`) and as
/// the batch driver records a failed job.
pub fn chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut s = e.to_string();
    let mut c = e.source();
    while let Some(x) = c {
        s.push_str(": ");
        s.push_str(&x.to_string());
        c = x.source();
    }
    s
}
