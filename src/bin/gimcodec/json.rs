//! The one JSON writer of the CLI (`info --json`, `psnr --json`, `rd.json`): values built as a tree and written
//! with escaping, so a mesh name with a quote in it cannot break the output.

use std::fmt::Write as _;

pub enum Json {
    Null,
    Bool(bool),
    /// Written in Rust's shortest round-trip form; NaN and infinities become `null`.
    Num(f64),
    /// Written with a fixed number of decimals (rounded figures in reports).
    Fixed(f64, usize),
    Int(i128),
    Str(String),
    Arr(Vec<Json>),
    Obj(Vec<(String, Json)>),
}

impl From<bool> for Json {
    fn from(v: bool) -> Self {
        Json::Bool(v)
    }
}

impl From<f64> for Json {
    fn from(v: f64) -> Self {
        Json::Num(v)
    }
}

impl From<&str> for Json {
    fn from(v: &str) -> Self {
        Json::Str(v.to_string())
    }
}

impl From<String> for Json {
    fn from(v: String) -> Self {
        Json::Str(v)
    }
}

macro_rules! from_int {
    ($($t:ty),*) => {$(
        impl From<$t> for Json {
            fn from(v: $t) -> Self {
                Json::Int(v as i128)
            }
        }
    )*};
}
from_int!(u8, u32, u64, usize, i64);

impl<T: Into<Json>> From<Option<T>> for Json {
    fn from(v: Option<T>) -> Self {
        v.map_or(Json::Null, Into::into)
    }
}

/// An object from `(key, value)` pairs, in order.
pub fn obj<const N: usize>(fields: [(&str, Json); N]) -> Json {
    Json::Obj(
        fields
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect(),
    )
}

fn escape(s: &str, o: &mut String) {
    o.push('"');
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            '\n' => o.push_str("\\n"),
            c if (c as u32) < 0x20 => {
                let _ = write!(o, "\\u{:04x}", c as u32);
            }
            c => o.push(c),
        }
    }
    o.push('"');
}

impl Json {
    /// On one line.
    pub fn compact(&self) -> String {
        let mut o = String::new();
        self.write(&mut o, None, 0);
        o
    }

    /// Indented by two spaces per level, except that arrays and objects holding only scalars stay on one line.
    pub fn pretty(&self) -> String {
        let mut o = String::new();
        self.write(&mut o, Some(2), 0);
        o
    }

    fn is_scalar(&self) -> bool {
        !matches!(self, Json::Arr(_) | Json::Obj(_))
    }

    fn write(&self, o: &mut String, indent: Option<usize>, depth: usize) {
        match self {
            Json::Null => o.push_str("null"),
            Json::Bool(b) => o.push_str(if *b { "true" } else { "false" }),
            Json::Num(v) if v.is_finite() => {
                let _ = write!(o, "{v}");
            }
            Json::Fixed(v, d) if v.is_finite() => {
                let _ = write!(o, "{v:.d$}");
            }
            Json::Num(_) | Json::Fixed(..) => o.push_str("null"),
            Json::Int(v) => {
                let _ = write!(o, "{v}");
            }
            Json::Str(s) => escape(s, o),
            Json::Arr(items) => {
                let flat = indent.is_none() || items.iter().all(Json::is_scalar);
                Self::list(o, '[', ']', items.len(), flat, indent, depth, |o, k, d| {
                    items[k].write(o, indent, d)
                });
            }
            Json::Obj(fields) => {
                let flat = indent.is_none() || fields.iter().all(|(_, v)| v.is_scalar());
                let flat = flat && (depth > 0 || indent.is_none());
                Self::list(o, '{', '}', fields.len(), flat, indent, depth, |o, k, d| {
                    escape(&fields[k].0, o);
                    o.push_str(": ");
                    fields[k].1.write(o, indent, d);
                });
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn list(
        o: &mut String,
        open: char,
        close: char,
        len: usize,
        flat: bool,
        indent: Option<usize>,
        depth: usize,
        mut item: impl FnMut(&mut String, usize, usize),
    ) {
        o.push(open);
        let step = indent.unwrap_or(0);
        for k in 0..len {
            if k > 0 {
                o.push(',');
                if flat {
                    o.push(' ');
                }
            }
            if !flat {
                o.push('\n');
                o.push_str(&" ".repeat(step * (depth + 1)));
            }
            item(o, k, depth + 1);
        }
        if !flat && len > 0 {
            o.push('\n');
            o.push_str(&" ".repeat(step * depth));
        }
        o.push(close);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_and_nests() {
        let v = obj([
            ("name", "a \"b\"\\\n".into()),
            ("n", 3usize.into()),
            ("x", f64::NAN.into()),
            ("list", Json::Arr(vec![1u32.into(), 2u32.into()])),
            ("rows", Json::Arr(vec![obj([("k", true.into())])])),
        ]);
        assert_eq!(
            v.compact(),
            r#"{"name": "a \"b\"\\\n", "n": 3, "x": null, "list": [1, 2], "rows": [{"k": true}]}"#
        );
        assert_eq!(
            v.pretty(),
            "{\n  \"name\": \"a \\\"b\\\"\\\\\\n\",\n  \"n\": 3,\n  \"x\": null,\n  \"list\": [1, 2],\n  \"rows\": [\n    {\"k\": true}\n  ]\n}"
        );
    }
}
