//! `[scene.format]` a scene is TOML 1.0: the `toml` crate reads TOML 1.1, so the syntax only 1.1
//! has is found first by a lexical scan that skips strings and comments, and refused with its
//! line and column.

/// The first TOML 1.1-only construct in `src`: its byte offset and what it is. Found: a newline
/// inside an inline table, a trailing comma before an inline table's `}`, the escapes `\e` and
/// `\xHH` in a basic string, and a time without seconds (`07:32`).
pub(super) fn first_toml11(src: &str) -> Option<(usize, &'static str)> {
    let b = src.as_bytes();
    let mut open: Vec<u8> = Vec::new();
    let mut last_token = 0u8;
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        match c {
            b'#' => i = b[i..].iter().position(|&x| x == b'\n').map_or(b.len(), |n| i + n),
            b'"' | b'\'' => {
                i = match string_end(b, i) {
                    Ok(end) => end,
                    Err(at) => return Some((at, "the escape \\e or \\xHH in a string")),
                };
                last_token = b'"';
                continue;
            }
            b'\n' if open.last() == Some(&b'{') => return Some((i, "a newline inside an inline table")),
            b'[' | b'{' => open.push(c),
            b']' => {
                open.pop();
            }
            b'}' => {
                if last_token == b',' {
                    return Some((i, "a trailing comma in an inline table"));
                }
                open.pop();
            }
            b'0'..=b'9' if is_short_time(b, i) => return Some((i, "a time without seconds")),
            _ => {}
        }
        if !c.is_ascii_whitespace() {
            last_token = c;
        }
        i += 1;
    }
    None
}

/// Whether `b[i..]` starts a time `HH:MM` with no `:SS` after it (and no digit before it).
fn is_short_time(b: &[u8], i: usize) -> bool {
    let d = |k: usize| b.get(k).is_some_and(u8::is_ascii_digit);
    (i == 0 || !d(i - 1)) && d(i) && d(i + 1) && b.get(i + 2) == Some(&b':') && d(i + 3) && d(i + 4) && b.get(i + 5) != Some(&b':')
}

/// The offset after the string starting at `start` (a quote), or the offset of a 1.1-only
/// escape inside it. An unclosed string ends at its line's or the text's end (the parser
/// reports it).
fn string_end(b: &[u8], start: usize) -> Result<usize, usize> {
    let q = b[start];
    let multi = b.get(start + 1) == Some(&q) && b.get(start + 2) == Some(&q);
    let mut i = start + if multi { 3 } else { 1 };
    while i < b.len() {
        match b[i] {
            b'\\' if q == b'"' => {
                if matches!(b.get(i + 1), Some(b'e' | b'x')) {
                    return Err(i);
                }
                i += 2;
                continue;
            }
            c if c == q && (!multi || (b.get(i + 1) == Some(&q) && b.get(i + 2) == Some(&q))) => {
                let mut end = i + if multi { 3 } else { 1 };
                // a multi-line string may end in up to two quotes of its own
                while multi && b.get(end) == Some(&q) && end < i + 5 {
                    end += 1;
                }
                return Ok(end);
            }
            b'\n' if !multi => return Ok(i),
            _ => {}
        }
        i += 1;
    }
    Ok(b.len())
}
