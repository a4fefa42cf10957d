//! RON text as JSON text, for the saved states apps before 0.4.0 wrote in RON: read as
//! JSON, they need no RON deserialiser of every state type in the page (RON's was ~0.8 MB of
//! the wasm module with eframe's).
//!
//! The mapping is serde's for the two formats: a struct `(a: 1)` and a map `{"k": 1}` become
//! objects, a tuple `(1, 2)` and a list `[1, 2]` arrays, `()` null, `Some(x)` x and `None`
//! null, a unit variant `fixed` the string `"fixed"`, a variant with data `Preset(name: "x")`
//! `{"Preset": {"name": "x"}}` (`V(x)`, a newtype variant, `{"V": x}`). Numbers are copied as
//! written (serde_json then parses the same digits: floats round-trip exactly); strings and
//! chars are decoded and written again as JSON strings.
//!
//! ```
//! use reward_studio::util::ron_to_json::ron_to_json;
//! assert_eq!(
//!     ron_to_json(r#"(name:"A \"b\"",mode:fixed,kind:Preset(name:"paper"),xs:[1.5,-2e-3],v:Some((1.0,2.0)),w:None)"#).unwrap(),
//!     r#"{"name":"A \"b\"","mode":"fixed","kind":{"Preset":{"name":"paper"}},"xs":[1.5,-2e-3],"v":[1.0,2.0],"w":null}"#
//! );
//! assert!(ron_to_json("(a: NaN)").is_err()); // JSON has no NaN
//! ```

use std::fmt;

/// Why a RON text could not be read: what was wrong, at which byte.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RonError {
    pub offset: usize,
    pub problem: String,
}

impl fmt::Display for RonError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "RON at byte {}: {}", self.offset, self.problem)
    }
}

impl std::error::Error for RonError {}

/// Deeper nesting than this is refused (a saved state nests a few levels).
const MAX_DEPTH: usize = 128;

/// The JSON text of the RON value `text` (one value, whitespace and comments around it).
pub fn ron_to_json(text: &str) -> Result<String, RonError> {
    let mut reader = Reader {
        text: text.as_bytes(),
        at: 0,
        out: String::with_capacity(text.len() + text.len() / 8),
    };
    reader.value(0)?;
    reader.skip_blank()?;
    if reader.at < reader.text.len() {
        return Err(reader.error("text after the value"));
    }
    Ok(reader.out)
}

/// What [`Reader::items`] read.
struct Items {
    count: usize,
    trailing_comma: bool,
}

struct Reader<'a> {
    text: &'a [u8],
    at: usize,
    out: String,
}

impl Reader<'_> {
    fn error(&self, problem: impl Into<String>) -> RonError {
        RonError {
            offset: self.at,
            problem: problem.into(),
        }
    }

    fn peek(&self) -> Option<u8> {
        self.text.get(self.at).copied()
    }

    /// Skip whitespace and `//` and `/* */` comments.
    fn skip_blank(&mut self) -> Result<(), RonError> {
        loop {
            match (self.peek(), self.text.get(self.at + 1)) {
                (Some(c), _) if c.is_ascii_whitespace() => self.at += 1,
                (Some(b'/'), Some(b'/')) => {
                    while self.peek().is_some_and(|c| c != b'\n') {
                        self.at += 1;
                    }
                }
                (Some(b'/'), Some(b'*')) => {
                    let start = self.at;
                    self.at += 2;
                    while !self.text[self.at..].starts_with(b"*/") {
                        if self.at >= self.text.len() {
                            self.at = start;
                            return Err(self.error("a comment that does not end"));
                        }
                        self.at += 1;
                    }
                    self.at += 2;
                }
                _ => return Ok(()),
            }
        }
    }

    /// Whether the next non-blank byte is `c` (then taken).
    fn eat(&mut self, c: u8) -> Result<bool, RonError> {
        self.skip_blank()?;
        if self.peek() == Some(c) {
            self.at += 1;
            return Ok(true);
        }
        Ok(false)
    }

    fn value(&mut self, depth: usize) -> Result<(), RonError> {
        if depth > MAX_DEPTH {
            return Err(self.error("nested too deeply"));
        }
        self.skip_blank()?;
        match self.peek() {
            None => Err(self.error("a value was expected, the text ended")),
            Some(b'"') => {
                let text = self.string()?;
                self.push_string(&text);
                Ok(())
            }
            Some(b'\'') => {
                let c = self.char()?;
                self.push_string(c.encode_utf8(&mut [0; 4]));
                Ok(())
            }
            Some(b'[') => {
                self.at += 1;
                self.sequence(depth)
            }
            Some(b'{') => {
                self.at += 1;
                self.map(depth)
            }
            Some(b'(') => {
                self.at += 1;
                self.parenthesised(depth)
            }
            Some(c) if c == b'-' || c == b'+' || c == b'.' || c.is_ascii_digit() => self.number(),
            Some(c) if c == b'_' || c.is_ascii_alphabetic() => self.named(depth),
            Some(c) => Err(self.error(format!("unexpected {:?}", c as char))),
        }
    }

    /// After `(`: `()`, a struct `(a: 1, …)`, or a tuple `(1, …)` (one value without a
    /// trailing comma is a newtype: the value itself).
    fn parenthesised(&mut self, depth: usize) -> Result<(), RonError> {
        if self.eat(b')')? {
            self.out.push_str("null");
            return Ok(());
        }
        if self.field_name_follows()? {
            return self.fields(depth);
        }
        let start = self.out.len();
        let items = self.items(b')', |r| r.value(depth + 1))?;
        if items.count > 1 || items.trailing_comma {
            self.out.insert(start, '[');
            self.out.push(']');
        }
        Ok(())
    }

    /// Whether an identifier and a `:` come next (a struct's field), without taking them.
    fn field_name_follows(&mut self) -> Result<bool, RonError> {
        self.skip_blank()?;
        let start = self.at;
        let found = self.identifier().is_some() && self.eat(b':')?;
        self.at = start;
        Ok(found)
    }

    /// `a: 1, b: 2)` as a JSON object.
    fn fields(&mut self, depth: usize) -> Result<(), RonError> {
        self.out.push('{');
        self.items(b')', |r| {
            r.skip_blank()?;
            let Some(name) = r.identifier() else {
                return Err(r.error("a field name expected"));
            };
            if !r.eat(b':')? {
                return Err(r.error("`:` expected after a field name"));
            }
            r.push_string(&name);
            r.out.push(':');
            r.value(depth + 1)
        })?;
        self.out.push('}');
        Ok(())
    }

    /// After `[`: the values up to `]`, as a JSON array.
    fn sequence(&mut self, depth: usize) -> Result<(), RonError> {
        self.out.push('[');
        self.items(b']', |r| r.value(depth + 1))?;
        self.out.push(']');
        Ok(())
    }

    /// After `{`: `key: value` pairs as a JSON object; a key that is not a string is written
    /// as one (serde_json reads number keys from strings).
    fn map(&mut self, depth: usize) -> Result<(), RonError> {
        self.out.push('{');
        self.items(b'}', |r| {
            r.skip_blank()?;
            let key_start = r.out.len();
            r.value(depth + 1)?;
            if !r.out[key_start..].starts_with('"') {
                let key = r.out.split_off(key_start);
                r.push_string(&key);
            }
            if !r.eat(b':')? {
                return Err(r.error("`:` expected after a map key"));
            }
            r.out.push(':');
            r.value(depth + 1)
        })?;
        self.out.push('}');
        Ok(())
    }

    /// Comma-separated items up to `close` (taken; a trailing comma allowed), each read by
    /// `item`, with a `,` written between them.
    fn items(
        &mut self,
        close: u8,
        mut item: impl FnMut(&mut Self) -> Result<(), RonError>,
    ) -> Result<Items, RonError> {
        let mut items = Items {
            count: 0,
            trailing_comma: false,
        };
        loop {
            if self.eat(close)? {
                return Ok(items);
            }
            if items.count > 0 {
                if !self.eat(b',')? {
                    return Err(self.error(format!("`,` or `{}` expected", close as char)));
                }
                if self.eat(close)? {
                    items.trailing_comma = true;
                    return Ok(items);
                }
                self.out.push(',');
            }
            item(self)?;
            items.count += 1;
        }
    }

    /// A bare word: `true`, `false`, `None`, `Some(x)`, a unit variant, or a variant with
    /// data `V(…)`.
    fn named(&mut self, depth: usize) -> Result<(), RonError> {
        let start = self.at;
        let Some(name) = self.identifier() else {
            return Err(self.error("a name expected"));
        };
        match name.as_str() {
            "true" | "false" => self.out.push_str(&name),
            "None" => self.out.push_str("null"),
            "inf" | "NaN" => {
                self.at = start;
                return Err(self.error(format!("{name}: JSON has no such number")));
            }
            "Some" => {
                if !self.eat(b'(')? {
                    return Err(self.error("`(` expected after Some"));
                }
                self.value(depth + 1)?;
                self.eat(b',')?;
                if !self.eat(b')')? {
                    return Err(self.error("`)` expected after Some's value"));
                }
            }
            _ if self.eat(b'(')? => {
                self.out.push('{');
                self.push_string(&name);
                self.out.push(':');
                self.parenthesised(depth + 1)?;
                self.out.push('}');
            }
            _ => self.push_string(&name),
        }
        Ok(())
    }

    /// An identifier at the cursor (taken), if one is there.
    fn identifier(&mut self) -> Option<String> {
        let start = self.at;
        let first = self.peek()?;
        if !(first == b'_' || first.is_ascii_alphabetic()) {
            return None;
        }
        while self
            .peek()
            .is_some_and(|c| c == b'_' || c.is_ascii_alphanumeric())
        {
            self.at += 1;
        }
        Some(String::from_utf8_lossy(&self.text[start..self.at]).into_owned())
    }

    /// A number as written (a leading `+` dropped; `1.` and `.5` completed for JSON).
    fn number(&mut self) -> Result<(), RonError> {
        let start = self.at;
        while self
            .peek()
            .is_some_and(|c| c.is_ascii_alphanumeric() || matches!(c, b'+' | b'-' | b'.' | b'_'))
        {
            self.at += 1;
        }
        let token = std::str::from_utf8(&self.text[start..self.at]).expect("ASCII");
        let token = token.strip_prefix('+').unwrap_or(token);
        let (sign, digits) = match token.strip_prefix('-') {
            Some(rest) => ("-", rest),
            None => ("", token),
        };
        if matches!(digits, "inf" | "NaN") {
            self.at = start;
            return Err(self.error(format!("{token}: JSON has no such number")));
        }
        let digits = digits.replace('_', "");
        let (mantissa, exponent) = match digits.find(['e', 'E']) {
            Some(i) => digits.split_at(i),
            None => (digits.as_str(), ""),
        };
        let mantissa = match (mantissa.strip_prefix('.'), mantissa.strip_suffix('.')) {
            (Some(fraction), _) => format!("0.{fraction}"),
            (_, Some(whole)) => whole.to_owned(),
            _ => mantissa.to_owned(),
        };
        let json = format!("{sign}{mantissa}{exponent}");
        if serde_json::from_str::<serde_json::Number>(&json).is_err() {
            self.at = start;
            return Err(self.error(format!("{token} is not a number JSON can hold")));
        }
        self.out.push_str(&json);
        Ok(())
    }

    /// A `"…"` string, its escapes decoded.
    fn string(&mut self) -> Result<String, RonError> {
        let start = self.at;
        self.at += 1;
        let mut text = String::new();
        loop {
            let rest = &self.text[self.at..];
            let run = rest
                .iter()
                .position(|&c| c == b'"' || c == b'\\')
                .ok_or_else(|| RonError {
                    offset: start,
                    problem: "a string that does not end".to_owned(),
                })?;
            text.push_str(
                std::str::from_utf8(&rest[..run]).map_err(|_| self.error("text is not UTF-8"))?,
            );
            self.at += run;
            if self.peek() == Some(b'"') {
                self.at += 1;
                return Ok(text);
            }
            self.at += 1;
            text.push(self.escape()?);
        }
    }

    /// A `'c'` char.
    fn char(&mut self) -> Result<char, RonError> {
        self.at += 1;
        let c = match self.peek() {
            Some(b'\\') => {
                self.at += 1;
                self.escape()?
            }
            Some(_) => {
                let rest = std::str::from_utf8(&self.text[self.at..])
                    .map_err(|_| self.error("text is not UTF-8"))?;
                let c = rest.chars().next().expect("a byte is there");
                self.at += c.len_utf8();
                c
            }
            None => return Err(self.error("a char that does not end")),
        };
        if self.peek() != Some(b'\'') {
            return Err(self.error("`'` expected after a char"));
        }
        self.at += 1;
        Ok(c)
    }

    /// After a `\`: the character its escape stands for.
    fn escape(&mut self) -> Result<char, RonError> {
        let c = self
            .peek()
            .ok_or_else(|| self.error("an escape at the end"))?;
        self.at += 1;
        Ok(match c {
            b'"' => '"',
            b'\'' => '\'',
            b'\\' => '\\',
            b'/' => '/',
            b'n' => '\n',
            b'r' => '\r',
            b't' => '\t',
            b'b' => '\u{8}',
            b'f' => '\u{c}',
            b'0' => '\0',
            b'x' => {
                let hex = self.text.get(self.at..self.at + 2).unwrap_or_default();
                self.at += 2;
                std::str::from_utf8(hex)
                    .ok()
                    .and_then(|h| u8::from_str_radix(h, 16).ok())
                    .filter(u8::is_ascii)
                    .map(char::from)
                    .ok_or_else(|| self.error("a bad \\x escape"))?
            }
            b'u' => {
                let braced = self.peek() == Some(b'{');
                let digits = if braced {
                    self.at += 1;
                    let end = self.text[self.at..]
                        .iter()
                        .position(|&c| c == b'}')
                        .ok_or_else(|| self.error("a \\u{…} escape that does not end"))?;
                    let digits = &self.text[self.at..self.at + end];
                    self.at += end + 1;
                    digits
                } else {
                    let digits = self.text.get(self.at..self.at + 4).unwrap_or_default();
                    self.at += 4;
                    digits
                };
                std::str::from_utf8(digits)
                    .ok()
                    .and_then(|h| u32::from_str_radix(h, 16).ok())
                    .and_then(char::from_u32)
                    .ok_or_else(|| self.error("a bad \\u escape"))?
            }
            other => return Err(self.error(format!("an unknown escape \\{}", other as char))),
        })
    }

    /// `text` as a JSON string (serde_json's escaping).
    fn push_string(&mut self, text: &str) {
        self.out
            .push_str(&serde_json::to_string(text).expect("a str serialises"));
    }
}

#[cfg(test)]
mod tests {
    use super::ron_to_json;

    fn json(ron: &str) -> serde_json::Value {
        let text = ron_to_json(ron).unwrap_or_else(|e| panic!("{ron}: {e}"));
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{ron} → {text}: {e}"))
    }

    #[test]
    fn each_ron_form_maps_to_serdes_json_form() {
        use serde_json::json as j;
        assert_eq!(json("()"), j!(null));
        assert_eq!(json("(1.0, 2.0)"), j!([1.0, 2.0]));
        assert_eq!(json("(1.0,)"), j!([1.0]));
        assert_eq!(json("(7)"), j!(7)); // a newtype
        assert_eq!(
            json("(a: 1, b: (c: true),)"),
            j!({"a": 1, "b": {"c": true}})
        );
        assert_eq!(json("[1, 2, 3,]"), j!([1, 2, 3]));
        assert_eq!(json("[]"), j!([]));
        assert_eq!(json(r#"{"k": 1, 2: "v"}"#), j!({"k": 1, "2": "v"}));
        assert_eq!(json("Some(Some(3))"), j!(3));
        assert_eq!(json("Some((1, 2),)"), j!([1, 2]));
        assert_eq!(json("None"), j!(null));
        assert_eq!(json("metres"), j!("metres"));
        assert_eq!(json("Move(x: 1)"), j!({"Move": {"x": 1}}));
        assert_eq!(json("Write(\"s\")"), j!({"Write": "s"}));
        assert_eq!(json("Pair(1, 2)"), j!({"Pair": [1, 2]}));
        assert_eq!(json("Empty()"), j!({"Empty": null}));
        assert_eq!(json("'x'"), j!("x"));
        assert_eq!(json("'\\n'"), j!("\n"));
        assert_eq!(json("+.5"), j!(0.5));
        assert_eq!(json("1."), j!(1));
        assert_eq!(json("-1_000.25e-1"), j!(-100.025));
        assert_eq!(
            json("// a comment\n ( /* here */ a : 1 ) // after"),
            j!({"a": 1})
        );
    }

    #[test]
    fn strings_keep_every_character() {
        let ron = r#""quote \" slash \\ tab \t nl \n \u{1F600} \u00e9 \x41 ±·ΔΘ""#;
        assert_eq!(
            json(ron),
            serde_json::json!("quote \" slash \\ tab \t nl \n 😀 é A ±·ΔΘ")
        );
    }

    #[test]
    fn floats_round_trip_bit_for_bit() {
        for x in [
            0.1,
            -0.30000000000000004,
            1e-300,
            f64::MIN_POSITIVE,
            f64::MAX,
            17.709159380834848,
            -0.0,
        ] {
            let ron = format!("(x: {x:?})");
            let back: serde_json::Value = json(&ron);
            let y = back["x"].as_f64().unwrap();
            assert_eq!(y.to_bits(), x.to_bits(), "{ron}");
        }
    }

    #[test]
    fn broken_text_says_what_and_where() {
        for (ron, offset, problem) in [
            ("(a: 1", 5, "`,` or `)` expected"),
            ("(a: NaN)", 4, "NaN: JSON has no such number"),
            ("(a: -inf)", 4, "-inf: JSON has no such number"),
            ("\"open", 0, "a string that does not end"),
            ("[1 2]", 3, "`,` or `]` expected"),
            ("(a: 1) x", 7, "text after the value"),
            ("", 0, "a value was expected, the text ended"),
            ("(a: \"\\q\")", 7, "an unknown escape \\q"),
        ] {
            let e = ron_to_json(ron).unwrap_err();
            assert_eq!((e.offset, e.problem.as_str()), (offset, problem), "{ron}");
        }
        let deep = "[".repeat(200) + &"]".repeat(200);
        assert_eq!(ron_to_json(&deep).unwrap_err().problem, "nested too deeply");
    }
}
