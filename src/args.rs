//! Command-line flags of the examples in `examples/` (which take a few numbers each and need no
//! argument parser).

/// The value of `--flag N` in `args` as a non-negative integer (`_` separators allowed), or
/// `default` when the flag is absent; an error names the flag when its value is missing or not a
/// number.
pub fn u64_flag(args: &[String], flag: &str, default: u64) -> Result<u64, String> {
    match args.iter().position(|a| a == flag) {
        None => Ok(default),
        Some(i) => {
            let v = args.get(i + 1).ok_or_else(|| format!("{flag} needs a number"))?;
            v.replace('_', "")
                .parse()
                .map_err(|_| format!("{flag}: expected a non-negative integer, found {v:?}"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::u64_flag;

    #[test]
    fn a_flag_gives_its_number_its_default_or_an_error_naming_it() {
        let args: Vec<String> = ["run", "--steps", "1_000", "--seed"].map(String::from).to_vec();
        assert_eq!(u64_flag(&args, "--steps", 5), Ok(1000));
        assert_eq!(u64_flag(&args, "--every", 5), Ok(5));
        assert_eq!(u64_flag(&args, "--seed", 1), Err("--seed needs a number".into()));
        let bad: Vec<String> = ["--steps", "ten"].map(String::from).to_vec();
        let e = u64_flag(&bad, "--steps", 5).unwrap_err();
        assert!(e.contains("--steps") && e.contains("\"ten\""), "{e}");
    }
}
