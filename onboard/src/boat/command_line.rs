//! The command line of every lakepatrol binary (`onboard`, `shore`,
//! `firmware_sim`, `sim_boat`) refuses bad flags the same way: one line on
//! stderr, led by the binary's name, exit code 2; `--help` and `--version`
//! print and exit 0.

use std::process::ExitCode;

/// The flags of `C`, or clap's refusal of them said in one line as
/// `NAME: what was wrong [possible values: …]` (the exit code to return).
pub fn parse<C: clap::Parser>(name: &str) -> Result<C, ExitCode> {
    C::try_parse().map_err(|e| {
        if !e.use_stderr() {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        eprintln!("{name}: {}", one_line(&e.to_string()));
        ExitCode::from(2)
    })
}

/// clap's lines (the error, its possible values, its usage), without its
/// tip, joined into one.
fn one_line(text: &str) -> String {
    let line = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
        .collect::<Vec<_>>()
        .join(" ");
    line.trim_start_matches("error: ").to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn claps_refusal_is_one_line_with_its_possible_values_and_no_tip() {
        let text = "error: invalid value 'x' for '--runner <RUNNER>'\n  [possible values: inprocess, processes]\n\nFor more information, try '--help'.\n";
        assert_eq!(
            one_line(text),
            "invalid value 'x' for '--runner <RUNNER>' [possible values: inprocess, processes]"
        );
    }
}
