//! Parsing of comma-separated number lists given on the command line (`--joints 0,-1.2,0.3,0,0.4,0`).

use crate::error::CliError;

/// Parses exactly `N` comma-separated finite numbers given to option `option` (e.g. `"--joints"`).
///
/// # Errors
/// A one-line [`CliError::input`] naming the option and the offending value: wrong count, a piece that is
/// not a number, NaN or infinity.
pub fn parse_list<const N: usize>(option: &str, text: &str) -> Result<[f64; N], CliError> {
    let pieces: Vec<&str> = if text.trim().is_empty() { Vec::new() } else { text.split(',').map(str::trim).collect() };
    if pieces.len() != N {
        return Err(CliError::input(format!(
            "{option}: expected {N} comma-separated numbers, got {} in `{text}`",
            pieces.len()
        )));
    }
    let mut out = [0.0; N];
    for (i, (slot, piece)) in out.iter_mut().zip(&pieces).enumerate() {
        let value: f64 = piece.parse().map_err(|_| {
            CliError::input(format!("{option}: value {} of {N} (`{piece}`) is not a number, in `{text}`", i + 1))
        })?;
        if !value.is_finite() {
            return Err(CliError::input(format!(
                "{option}: value {} of {N} (`{piece}`) must be finite, in `{text}`",
                i + 1
            )));
        }
        *slot = value;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn good_and_bad_lists() {
        assert_eq!(parse_list::<3>("--position", "1, -2,3e-1").unwrap(), [1.0, -2.0, 0.3]);
        for bad in ["1,2", "1,2,3,4", "", "1,,3", "1,x,3", "1,nan,3", "inf,1,2", "1,2,-infinity"] {
            let e = parse_list::<3>("--position", bad).unwrap_err();
            assert_eq!(e.code, 2);
            assert!(e.message.starts_with("--position: "), "{}", e.message);
        }
    }
}
