//! e. Functions a reader can hold: no function of a library source (`crates/*/src/**/*.rs`)
//! is over 100 lines, counted from the line of its `fn` to the line of its closing brace.
//! Free functions, methods and nested functions count alike; test code inside a source
//! file (an item under `#[cfg(test)]`, such as `mod tests`) does not.
//!
//! The scan is lexical: it blanks comments, strings and character literals, finds each
//! `fn NAME` and follows its body's braces. The one way out is a comment of the fixed form
//! [`EXEMPTION`] in the comment and attribute lines directly above the `fn`, for a
//! bit-exact kernel whose order of operations a split would obscure; an exemption on a
//! function of 100 lines or fewer is an offence too, so none outlives its reason.

use super::{read_required, report, rust_files};

const FN_MAX_LINES: usize = 100;

/// The one way out of the rule, followed by the reason.
const EXEMPTION: &str = "// tidy: long-fn — bit-exact kernel: ";

/// A function found in a source: its name, the 1-based line of its `fn` and its length in
/// lines (the `fn` line to the closing brace's).
#[derive(Debug, PartialEq)]
struct Function {
    name: String,
    line: usize,
    lines: usize,
}

/// `text` with every comment, string and character literal replaced by spaces (newlines
/// kept), so that braces and `fn`s in them do not count and byte offsets keep their lines.
fn code_only(text: &str) -> Vec<u8> {
    let src = text.as_bytes();
    let mut out = src.to_vec();
    let blank = |out: &mut Vec<u8>, from: usize, to: usize| {
        for b in &mut out[from..to.min(src.len())] {
            if *b != b'\n' {
                *b = b' ';
            }
        }
    };
    let ident = |b: u8| b == b'_' || b.is_ascii_alphanumeric();
    let mut i = 0;
    while i < src.len() {
        let rest = &src[i..];
        let after_ident = i > 0 && ident(src[i - 1]);
        let end = if rest.starts_with(b"//") {
            rest.iter()
                .position(|&b| b == b'\n')
                .map_or(src.len(), |n| i + n)
        } else if rest.starts_with(b"/*") {
            block_comment_end(src, i)
        } else if let Some(n) = raw_string_start(rest).filter(|_| !after_ident) {
            raw_string_end(src, i, n)
        } else if rest[0] == b'"' {
            string_end(src, i + 1)
        } else if rest[0] == b'\'' {
            match char_literal_end(src, i) {
                Some(end) => end,
                None => {
                    i += 1; // a lifetime or a label
                    continue;
                }
            }
        } else {
            i += 1;
            continue;
        };
        blank(&mut out, i, end);
        i = end;
    }
    out
}

/// The end (exclusive) of the block comment opening at `at`, nested ones included.
fn block_comment_end(src: &[u8], at: usize) -> usize {
    let (mut depth, mut i) = (0usize, at);
    while i < src.len() {
        if src[i..].starts_with(b"/*") {
            depth += 1;
            i += 2;
        } else if src[i..].starts_with(b"*/") {
            depth -= 1;
            i += 2;
            if depth == 0 {
                return i;
            }
        } else {
            i += 1;
        }
    }
    src.len()
}

/// For a raw string (`r"`, `r#"`, `br##"`, `cr"`) at the start of `rest`: the number of
/// `#`s.
fn raw_string_start(rest: &[u8]) -> Option<usize> {
    let after_prefix = match rest {
        [b'b' | b'c', b'r', ..] => &rest[2..],
        [b'r', ..] => &rest[1..],
        _ => return None,
    };
    let hashes = after_prefix.iter().take_while(|&&b| b == b'#').count();
    (after_prefix.get(hashes) == Some(&b'"')).then_some(hashes)
}

/// The end (exclusive) of the raw string at `at` with `hashes` `#`s.
fn raw_string_end(src: &[u8], at: usize, hashes: usize) -> usize {
    let open = src[at..]
        .iter()
        .position(|&b| b == b'"')
        .map_or(src.len(), |n| at + n);
    let mut close = vec![b'"'];
    close.extend(std::iter::repeat_n(b'#', hashes));
    src[open + 1..]
        .windows(close.len())
        .position(|w| w == close.as_slice())
        .map_or(src.len(), |n| open + 1 + n + close.len())
}

/// The end (exclusive) of the string whose text starts at `from` (after its `"`).
fn string_end(src: &[u8], from: usize) -> usize {
    let mut i = from;
    while i < src.len() {
        match src[i] {
            b'\\' => i += 2,
            b'"' => return i + 1,
            _ => i += 1,
        }
    }
    src.len()
}

/// The end (exclusive) of the character literal at `at` (`'a'`, `'\n'`, `'\u{7b}'`, `'é'`),
/// or `None` where the quote starts a lifetime or a label.
fn char_literal_end(src: &[u8], at: usize) -> Option<usize> {
    let next = *src.get(at + 1)?;
    if next == b'\\' {
        let close = src[at + 3..].iter().position(|&b| b == b'\'')?;
        return Some(at + 3 + close + 1);
    }
    // one character, of one to four bytes, then the closing quote
    let width = match next {
        b if b < 0x80 => 1,
        b if b >= 0xF0 => 4,
        b if b >= 0xE0 => 3,
        _ => 2,
    };
    (src.get(at + 1 + width) == Some(&b'\'') && next != b'\'').then_some(at + 2 + width)
}

/// The index of the brace closing the one at `open`, in blanked code.
fn matching_brace(code: &[u8], open: usize) -> Option<usize> {
    let mut depth = 0usize;
    for (i, &b) in code.iter().enumerate().skip(open) {
        match b {
            b'{' => depth += 1,
            b'}' => {
                depth -= 1;
                if depth == 0 {
                    return Some(i);
                }
            }
            _ => {}
        }
    }
    None
}

/// Where the item starting at `from` ends: the brace closing its body, or its `;` (the
/// first `{` or `;` outside parentheses and brackets, so `[u8; 4]` in a signature is not
/// taken for the end).
fn item_end(code: &[u8], from: usize) -> Option<(usize, bool)> {
    let mut depth = 0i64;
    for (i, &b) in code.iter().enumerate().skip(from) {
        match b {
            b'(' | b'[' => depth += 1,
            b')' | b']' => depth -= 1,
            b';' if depth == 0 => return Some((i, false)),
            b'{' if depth == 0 => return matching_brace(code, i).map(|end| (end, true)),
            _ => {}
        }
    }
    None
}

/// The byte ranges of the items under `#[cfg(test)]`: test code, exempt from the rule.
fn test_items(code: &[u8]) -> Vec<(usize, usize)> {
    let attribute = b"#[cfg(test)]";
    code.windows(attribute.len())
        .enumerate()
        .filter(|(_, w)| *w == attribute)
        .filter_map(|(at, _)| item_end(code, at + attribute.len()).map(|(end, _)| (at, end)))
        .collect()
}

/// Every function with a body in `text` outside test code.
fn functions(text: &str) -> Vec<Function> {
    let code = code_only(text);
    let tests = test_items(&code);
    let ident = |b: u8| b == b'_' || b.is_ascii_alphanumeric();
    let line_of = |at: usize| code[..at].iter().filter(|&&b| b == b'\n').count() + 1;
    let mut found = Vec::new();
    for at in 0..code.len().saturating_sub(3) {
        let keyword = &code[at..at + 3];
        if &keyword[..2] != b"fn"
            || !keyword[2].is_ascii_whitespace()
            || (at > 0 && ident(code[at - 1]))
            || tests.iter().any(|&(from, to)| (from..=to).contains(&at))
        {
            continue;
        }
        let start = at
            + 2
            + code[at + 2..]
                .iter()
                .take_while(|b| b.is_ascii_whitespace())
                .count();
        let name_len = code[start..].iter().take_while(|&&b| ident(b)).count();
        if name_len == 0 || code[start].is_ascii_digit() {
            continue;
        }
        let Some((end, true)) = item_end(&code, start + name_len) else {
            continue; // a declaration without a body
        };
        let line = line_of(at);
        found.push(Function {
            name: String::from_utf8_lossy(&code[start..start + name_len]).into_owned(),
            line,
            lines: line_of(end) - line + 1,
        });
    }
    found
}

/// Whether the comment and attribute lines directly above line `line` (1-based) hold an
/// exemption with a reason.
fn exempted(text: &str, line: usize) -> bool {
    text.lines()
        .take(line - 1)
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .map(str::trim_start)
        .take_while(|l| l.starts_with("//") || l.starts_with("#["))
        .any(|l| {
            l.strip_prefix(EXEMPTION)
                .is_some_and(|why| !why.trim().is_empty())
        })
}

fn is_library_source(file: &str) -> bool {
    let parts: Vec<&str> = file.split('/').collect();
    parts.len() >= 4 && parts[0] == "crates" && parts[2] == "src"
}

#[test]
fn no_library_function_is_over_100_lines() {
    let mut offences = Vec::new();
    let mut seen = 0;
    for file in rust_files().filter(|f| is_library_source(f)) {
        let text = read_required(file);
        for f in functions(&text) {
            seen += 1;
            let long = f.lines > FN_MAX_LINES;
            match (long, exempted(&text, f.line)) {
                (true, false) => offences.push(format!(
                    "{file}:{}: fn {} is {} lines, more than {FN_MAX_LINES}",
                    f.line, f.name, f.lines
                )),
                (false, true) => offences.push(format!(
                    "{file}:{}: fn {} is {} lines, yet exempted as long (drop the `{}` comment)",
                    f.line,
                    f.name,
                    f.lines,
                    EXEMPTION.trim_end()
                )),
                _ => {}
            }
        }
    }
    assert!(
        seen > 500,
        "only {seen} functions found in the library sources: the scan is broken"
    );
    report(
        "library functions over 100 lines (split them into steps a reader can hold; only a \
         bit-exact kernel may be exempted, by a comment of the form \
         `// tidy: long-fn — bit-exact kernel: <why>` directly above it)",
        &offences,
    );
}

#[test]
fn the_function_scan_reads_tricky_rust() {
    let text = r####"//! doc { not code
fn plain(x: [u8; 4]) -> u8 {
    let s = "}}} fn fake() {";
    let r = r#"}" fn raw() { "#;
    let c = '}';
    let e = '\'';
    let u = '\u{7d}';
    let w = 'é';
    let b = b'{';
    /* } /* nested } */ fn in_comment() { */
    // } fn in_line_comment() {
    x[0]
}

impl<'a> Holder<'a> {
    pub(crate) fn method(&'a self) -> &'a str
    where
        Self: Sized,
    {
        fn nested() {}
        'outer: loop {
            break 'outer;
        }
        self.0
    }

    fn declared(&self);
}

#[cfg(test)]
mod tests {
    fn a_test() {
        let x = 1;
    }
}

#[cfg(test)]
fn a_test_helper() {}

// tidy: long-fn — bit-exact kernel: the steps follow the reference's order
#[inline]
fn kernel() {
}
"####;
    let found = functions(text);
    let summary: Vec<(&str, usize, usize)> = found
        .iter()
        .map(|f| (f.name.as_str(), f.line, f.lines))
        .collect();
    assert_eq!(
        summary,
        [
            ("plain", 2, 12),
            ("method", 16, 10),
            ("nested", 20, 1),
            ("kernel", 42, 2)
        ]
    );
    assert!(exempted(text, 42));
    assert!(!exempted(text, 16));
    assert!(!exempted(text, 2));
}
