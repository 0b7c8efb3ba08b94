//! clap value parsers for the numeric options: each refuses what the option cannot mean
//! (`nan`, an infinity, a zero count) with a message saying what it accepts.

/// Chains run at once: each holds a full state of the network, and more than this many only
/// multiply memory and time without changing the estimate.
pub const MAX_CHAINS: usize = 1024;

/// A count of at least 1 (a count of steps, tries or flips, where 0 would do nothing).
pub fn at_least_one(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(0) => Err("0 would do nothing; give at least 1".into()),
        Ok(n) => Ok(n),
        Err(_) => Err(format!("`{s}` is not a whole number of at least 1")),
    }
}

/// A number of chains: 1 to [`MAX_CHAINS`].
pub fn chains(s: &str) -> Result<usize, String> {
    match at_least_one(s)? {
        n if n > MAX_CHAINS => Err(format!(
            "{n} chains is more than {MAX_CHAINS}; each chain holds a whole state of the network \
             (use more --samples per chain instead)"
        )),
        n => Ok(n),
    }
}

/// A number typed for an option, within `lo` to `hi` (`lo` itself only when `lo_included`);
/// otherwise `` `s` is not WHAT``. Non-finite values are never within.
pub fn bounded(s: &str, lo: f64, lo_included: bool, hi: f64, what: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if (v > lo || (lo_included && v == lo)) && v <= hi => Ok(v),
        _ => Err(format!("`{s}` is not {what}")),
    }
}

fn number(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(format!("`{s}` is not a finite number")),
        Err(_) => Err(format!("`{s}` is not a number")),
    }
}

/// Any finite number (a mean, a cost).
pub fn finite(s: &str) -> Result<f64, String> {
    number(s)
}

/// A finite number above 0 (a temperature, a standard deviation).
pub fn positive(s: &str) -> Result<f64, String> {
    match number(s)? {
        x if x > 0.0 => Ok(x),
        x => Err(format!("{x} is not above 0")),
    }
}

/// A finite number of at least 0 (a penalty, a least gain, a margin).
pub fn non_negative(s: &str) -> Result<f64, String> {
    match number(s)? {
        x if x >= 0.0 => Ok(x),
        x => Err(format!("{x} is below 0")),
    }
}

/// A share of a whole that leaves something: above 0, at most 1 (a learning-curve point).
pub fn fraction(s: &str) -> Result<f64, String> {
    match number(s)? {
        x if x > 0.0 && x <= 1.0 => Ok(x),
        x => Err(format!("{x} is not a fraction in (0, 1]")),
    }
}

/// A share that leaves something on both sides: strictly between 0 and 1 (a training share).
pub fn open_fraction(s: &str) -> Result<f64, String> {
    match number(s)? {
        x if x > 0.0 && x < 1.0 => Ok(x),
        x => Err(format!("{x} is not a fraction strictly between 0 and 1")),
    }
}

/// A probability: 0 to 1.
pub fn probability(s: &str) -> Result<f64, String> {
    match number(s)? {
        x if (0.0..=1.0).contains(&x) => Ok(x),
        x => Err(format!("{x} is not a probability (0 to 1)")),
    }
}

/// A percentage: 0 to 100.
pub fn percent(s: &str) -> Result<f64, String> {
    match number(s)? {
        x if (0.0..=100.0).contains(&x) => Ok(x),
        x => Err(format!("{x} is not a percentage (0 to 100)")),
    }
}

/// A Gelman-Rubin threshold: R-hat is at least 1, so a threshold must be above 1.
pub fn rhat(s: &str) -> Result<f64, String> {
    match number(s)? {
        x if x > 1.0 => Ok(x),
        x => Err(format!(
            "{x} cannot be reached: the Gelman-Rubin statistic is at least 1 (try 1.05)"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meaningless_numbers_are_refused() {
        assert_eq!(at_least_one("3"), Ok(3));
        assert!(at_least_one("0").unwrap_err().contains("at least 1"));
        assert!(at_least_one("-1").is_err());
        assert_eq!(chains("1024"), Ok(1024));
        assert!(chains("1000000").unwrap_err().contains("more than 1024"));
        for bad in ["nan", "NaN", "inf", "-inf", "infinity", "x", ""] {
            assert!(finite(bad).is_err(), "{bad}");
            assert!(positive(bad).is_err(), "{bad}");
            assert!(probability(bad).is_err(), "{bad}");
            assert!(percent(bad).is_err(), "{bad}");
            assert!(rhat(bad).is_err(), "{bad}");
        }
        assert_eq!(finite("-2.5"), Ok(-2.5));
        assert!(positive("0").is_err() && positive("-1").is_err());
        assert_eq!(non_negative("0"), Ok(0.0));
        assert!(non_negative("-0.5").is_err() && non_negative("inf").is_err());
        assert!(non_negative("nan").is_err());
        assert_eq!(fraction("1"), Ok(1.0));
        assert!(fraction("0").is_err() && fraction("nan").is_err() && fraction("1.5").is_err());
        assert_eq!(open_fraction("0.8"), Ok(0.8));
        assert!(open_fraction("1").is_err() && open_fraction("0").is_err());
        assert_eq!(probability("1"), Ok(1.0));
        assert!(probability("1.5").is_err());
        assert_eq!(percent("100"), Ok(100.0));
        assert!(percent("101").is_err() && percent("-1").is_err());
        assert!(rhat("1").is_err());
        assert_eq!(rhat("1.05"), Ok(1.05));
    }
}
