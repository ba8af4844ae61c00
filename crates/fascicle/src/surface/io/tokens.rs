//! Byte-level helpers shared by the surface readers: a whitespace tokenizer that knows its line
//! and byte position (text formats and the ASCII headers of binary ones), number parsing, and
//! bounds-checked big/little-endian reads.

/// Whitespace-separated tokens of a byte buffer, with the 1-based line and the byte offset of
/// the last token returned. Never allocates.
#[derive(Debug, Clone)]
pub(crate) struct Tokens<'a> {
    bytes: &'a [u8],
    pos: usize,
    current_line: usize,
    token_line: usize,
    token_start: usize,
}

impl<'a> Tokens<'a> {
    /// Tokens of `bytes` from offset `start` (whose line is `line`).
    pub(crate) fn new(bytes: &'a [u8], start: usize, line: usize) -> Self {
        Tokens {
            bytes,
            pos: start.min(bytes.len()),
            current_line: line,
            token_line: line,
            token_start: start,
        }
    }

    /// The next token, or `None` at the end of the buffer.
    pub(crate) fn next_token(&mut self) -> Option<&'a [u8]> {
        self.skip_whitespace();
        let start = self.pos;
        let rest = self.bytes.get(start..)?;
        if rest.is_empty() {
            return None;
        }
        let len = rest
            .iter()
            .position(|b| b.is_ascii_whitespace())
            .unwrap_or(rest.len());
        self.pos = start + len;
        self.token_line = self.current_line;
        self.token_start = start;
        rest.get(..len)
    }

    /// The next token if it is on the current line (does not cross a newline).
    pub(crate) fn next_on_line(&mut self) -> Option<&'a [u8]> {
        let rest = self.bytes.get(self.pos..)?;
        let gap = rest
            .iter()
            .position(|b| !b.is_ascii_whitespace() || *b == b'\n')
            .unwrap_or(rest.len());
        if rest.get(gap) == Some(&b'\n') || gap == rest.len() {
            return None;
        }
        self.next_token()
    }

    /// The rest of the current line after the last token (without the line break, trimmed),
    /// moving past the line break.
    pub(crate) fn rest_of_line(&mut self) -> &'a [u8] {
        let rest = self.bytes.get(self.pos..).unwrap_or(&[]);
        let len = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        let text = rest.get(..len).unwrap_or(&[]);
        self.pos += len;
        if self.pos < self.bytes.len() {
            self.pos += 1;
            self.current_line += 1;
        }
        text.trim_ascii()
    }

    /// Moves past the next line break (binary data follows the line of its keyword).
    pub(crate) fn skip_line(&mut self) {
        let _ = self.rest_of_line();
    }

    fn skip_whitespace(&mut self) {
        while let Some(&b) = self.bytes.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            if b == b'\n' {
                self.current_line += 1;
            }
            self.pos += 1;
        }
    }

    /// Line of the last token returned (1-based).
    pub(crate) fn line(&self) -> usize {
        self.token_line
    }

    /// Byte offset of the last token returned.
    pub(crate) fn token_offset(&self) -> usize {
        self.token_start
    }

    /// Current byte offset (just after the last token or line consumed).
    pub(crate) fn offset(&self) -> usize {
        self.pos
    }

    /// Moves to byte offset `pos` (after a binary block); the line count is no longer exact.
    pub(crate) fn seek(&mut self, pos: usize) {
        self.pos = pos.min(self.bytes.len());
    }

    /// The whole buffer being tokenized.
    pub(crate) fn buffer(&self) -> &'a [u8] {
        self.bytes
    }

    /// Bytes left after the current position.
    pub(crate) fn remaining(&self) -> usize {
        self.bytes.len().saturating_sub(self.pos)
    }
}

/// Parses a decimal floating-point token (`inf` and `nan` parse; callers check finiteness).
pub(crate) fn parse_f64(token: &[u8]) -> Option<f64> {
    std::str::from_utf8(token).ok()?.parse().ok()
}

/// Parses a decimal integer token; an integral float such as `3.0` or `1e2` is accepted too
/// (some writers print every value as a float).
pub(crate) fn parse_i64(token: &[u8]) -> Option<i64> {
    let text = std::str::from_utf8(token).ok()?;
    if let Ok(v) = text.parse::<i64>() {
        return Some(v);
    }
    let f: f64 = text.parse().ok()?;
    if f.fract() == 0.0 && f.abs() < 9.0e15 {
        Some(f as i64)
    } else {
        None
    }
}

/// A short, printable rendering of a token for error messages.
pub(crate) fn show(token: &[u8]) -> String {
    let text = String::from_utf8_lossy(token);
    let mut s: String = text
        .chars()
        .take(40)
        .map(|c| if c.is_control() { '?' } else { c })
        .collect();
    if text.chars().count() > 40 {
        s.push_str("...");
    }
    s
}

/// Byte order of a binary block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Endian {
    Little,
    Big,
}

/// A binary scalar type of the PLY and legacy VTK formats (each format names them its own way).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum BinaryScalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl BinaryScalar {
    /// Its size in bytes.
    pub(crate) fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::I64 | Self::U64 | Self::F64 => 8,
        }
    }

    pub(crate) fn is_integer(self) -> bool {
        !matches!(self, Self::F32 | Self::F64)
    }

    /// The value at `offset`, as `f64` (exact but for 64-bit integers beyond 2^53, which round:
    /// no index or label takes such values).
    pub(crate) fn decode(self, bytes: &[u8], offset: usize, endian: Endian) -> Option<f64> {
        macro_rules! num {
            ($t:ty, $n:literal) => {{
                let b = bytes_at::<$n>(bytes, offset)?;
                match endian {
                    Endian::Little => <$t>::from_le_bytes(b),
                    Endian::Big => <$t>::from_be_bytes(b),
                }
            }};
        }
        Some(match self {
            Self::I8 => f64::from(num!(i8, 1)),
            Self::U8 => f64::from(num!(u8, 1)),
            Self::I16 => f64::from(num!(i16, 2)),
            Self::U16 => f64::from(num!(u16, 2)),
            Self::I32 => f64::from(num!(i32, 4)),
            Self::U32 => f64::from(num!(u32, 4)),
            Self::I64 => num!(i64, 8) as f64,
            Self::U64 => num!(u64, 8) as f64,
            Self::F32 => f64::from(num!(f32, 4)),
            Self::F64 => num!(f64, 8),
        })
    }
}

/// `N` bytes at `offset`, or `None` past the end.
#[inline]
pub(crate) fn bytes_at<const N: usize>(bytes: &[u8], offset: usize) -> Option<[u8; N]> {
    let end = offset.checked_add(N)?;
    bytes.get(offset..end)?.try_into().ok()
}

/// Little-endian `u32` at `offset`.
#[inline]
pub(crate) fn u32_le(bytes: &[u8], offset: usize) -> Option<u32> {
    bytes_at::<4>(bytes, offset).map(u32::from_le_bytes)
}

/// Little-endian `f32` at `offset`.
#[inline]
pub(crate) fn f32_le(bytes: &[u8], offset: usize) -> Option<f32> {
    bytes_at::<4>(bytes, offset).map(f32::from_le_bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_track_lines_and_rest_of_line() {
        let text = b"solid my part\n  facet normal 0 0 1\r\n\n vertex 1 2 3\n";
        let mut t = Tokens::new(text, 0, 1);
        assert_eq!(t.next_token(), Some(&b"solid"[..]));
        assert_eq!(t.rest_of_line(), b"my part");
        assert_eq!(t.next_token(), Some(&b"facet"[..]));
        assert_eq!(t.line(), 2);
        assert_eq!(t.next_on_line(), Some(&b"normal"[..]));
        t.skip_line();
        assert_eq!(t.next_on_line(), None);
        assert_eq!(t.next_token(), Some(&b"vertex"[..]));
        assert_eq!(t.line(), 4);
        assert_eq!(t.token_offset(), 38);
    }

    #[test]
    fn integers_accept_integral_floats_only() {
        assert_eq!(parse_i64(b"-12"), Some(-12));
        assert_eq!(parse_i64(b"3.0"), Some(3));
        assert_eq!(parse_i64(b"3.5"), None);
        assert_eq!(parse_i64(b"x"), None);
        assert_eq!(parse_f64(b"1e-3"), Some(1e-3));
        assert_eq!(bytes_at::<4>(b"abc", 0), None);
        assert_eq!(bytes_at::<2>(b"abc", usize::MAX), None);
    }
}
