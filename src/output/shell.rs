//! Commands gyromc prints for the user to paste ("resume with: …"): every word shell-quoted,
//! and the binary named as it was invoked.

/// `word` as one POSIX shell word: left bare when it holds only characters no shell treats
/// specially, else in single quotes (a `'` inside written as `'\''`).
pub fn quote(word: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c);
    if !word.is_empty() && word.chars().all(plain) {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

/// Words joined into one command line, each quoted.
pub fn command<S: AsRef<str>>(words: &[S]) -> String {
    words
        .iter()
        .map(|w| quote(w.as_ref()))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The gyromc binary as this process was invoked (`target/release/gyromc`, or `gyromc` from
/// the PATH); `gyromc` when the process is not gyromc itself (a test calling the library).
pub fn gyromc_binary() -> String {
    std::env::args_os()
        .next()
        .map(|a| a.to_string_lossy().into_owned())
        .filter(|a| {
            std::path::Path::new(a)
                .file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("gyromc"))
        })
        .unwrap_or_else(|| "gyromc".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_with_spaces_semicolons_or_quotes_stay_one_word() {
        assert_eq!(quote("configs/smoke.toml"), "configs/smoke.toml");
        assert_eq!(quote("my out"), "'my out'");
        assert_eq!(quote("a;rm -rf x"), "'a;rm -rf x'");
        assert_eq!(quote("it's"), r"'it'\''s'");
        assert_eq!(quote(""), "''");
        assert_eq!(quote("$HOME"), "'$HOME'");
        assert_eq!(
            command(&["gyromc", "run", "a b.toml", "--resume"]),
            "gyromc run 'a b.toml' --resume"
        );
    }
}
