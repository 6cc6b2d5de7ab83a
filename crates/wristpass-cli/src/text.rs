//! User strings echoed to the terminal or into plots (titles, names in error messages) go through
//! [`printable`], so that an ANSI escape sequence or a control character in a file cannot drive the
//! user's terminal.

/// `text` with every control character (C0, DEL, C1: ESC among them) and every bidirectional override
/// written as a visible `\u{XX}` escape; everything else unchanged.
pub fn printable(text: &str) -> String {
    if !text.chars().any(is_unsafe) {
        return text.to_string();
    }
    let mut out = String::with_capacity(text.len() + 16);
    for c in text.chars() {
        if is_unsafe(c) {
            out.push_str(&format!("\\u{{{:x}}}", u32::from(c)));
        } else {
            out.push(c);
        }
    }
    out
}

fn is_unsafe(c: char) -> bool {
    c.is_control() || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_are_made_visible() {
        assert_eq!(printable("Fig. 10 — θ"), "Fig. 10 — θ");
        assert_eq!(printable("a\u{1b}[31mred\u{7}"), "a\\u{1b}[31mred\\u{7}");
        assert_eq!(printable("x\ny\u{202e}"), "x\\u{a}y\\u{202e}");
        assert_eq!(printable("\u{9b}2J"), "\\u{9b}2J");
    }
}
