//! One-line laws of two-terminal networks: `|` is parallel, `series(a, b, …)` is series,
//! parentheses group, a symbol's first letter is its kind (`k` spring, `c` damper, `b` inerter).
//! [`expand`] turns a law into branches between numbered nodes (0 = `from`, 1 = `to`, 2.. the
//! internal nodes of the series combinations).

/// What a branch is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// Force `k δ`.
    Spring,
    /// Force `c δ̇`.
    Damper,
    /// Force `b δ̈`.
    Inerter,
}

impl Kind {
    /// The kind named by a symbol's first letter.
    pub(crate) fn of_symbol(symbol: &str) -> Option<Kind> {
        match symbol.chars().next() {
            Some('k') => Some(Kind::Spring),
            Some('c') => Some(Kind::Damper),
            Some('b') => Some(Kind::Inerter),
            _ => None,
        }
    }

    /// The SI unit of the coefficient.
    pub(crate) fn unit(self) -> &'static str {
        match self {
            Kind::Spring => "N/m",
            Kind::Damper => "N s/m",
            Kind::Inerter => "kg",
        }
    }
}

/// A parsed law.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Law {
    /// One element, by symbol.
    Symbol(String),
    /// Parallel combination.
    Parallel(Vec<Law>),
    /// Series combination, in order from `from` to `to`.
    Series(Vec<Law>),
}

/// One primitive branch between two nodes.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Branch {
    /// First node (its extension is measured from it).
    pub from: usize,
    /// Second node.
    pub to: usize,
    /// Kind.
    pub kind: Kind,
    /// The symbol of its coefficient.
    pub symbol: String,
}

struct Parser<'a> {
    chars: Vec<char>,
    pos: usize,
    text: &'a str,
}

impl Parser<'_> {
    fn skip(&mut self) {
        while self.pos < self.chars.len() && self.chars[self.pos].is_whitespace() {
            self.pos += 1;
        }
    }
    fn peek(&mut self) -> Option<char> {
        self.skip();
        self.chars.get(self.pos).copied()
    }
    fn expect(&mut self, c: char) -> Result<(), String> {
        if self.peek() == Some(c) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.at(&format!("expected `{c}`")))
        }
    }
    fn at(&self, what: &str) -> String {
        format!("{what} at column {} of `{}`", self.pos + 1, self.text)
    }
    fn word(&mut self) -> String {
        self.skip();
        let start = self.pos;
        while self.pos < self.chars.len()
            && (self.chars[self.pos].is_alphanumeric() || self.chars[self.pos] == '_')
        {
            self.pos += 1;
        }
        self.chars[start..self.pos].iter().collect()
    }
    fn parallel(&mut self) -> Result<Law, String> {
        let mut parts = vec![self.term()?];
        while self.peek() == Some('|') {
            self.pos += 1;
            parts.push(self.term()?);
        }
        Ok(if parts.len() == 1 {
            parts.remove(0)
        } else {
            Law::Parallel(parts)
        })
    }
    fn term(&mut self) -> Result<Law, String> {
        if self.peek() == Some('(') {
            self.pos += 1;
            let inner = self.parallel()?;
            self.expect(')')?;
            return Ok(inner);
        }
        let word = self.word();
        if word.is_empty() {
            return Err(self.at("expected a symbol, `series(` or `(`"));
        }
        if word == "series" {
            self.expect('(')?;
            let mut parts = vec![self.parallel()?];
            while self.peek() == Some(',') {
                self.pos += 1;
                parts.push(self.parallel()?);
            }
            self.expect(')')?;
            return Ok(if parts.len() == 1 {
                parts.remove(0)
            } else {
                Law::Series(parts)
            });
        }
        if Kind::of_symbol(&word).is_none() {
            return Err(format!(
                "symbol `{word}` of `{}` must start with `k` (spring), `c` (damper) or `b` \
                 (inerter)",
                self.text
            ));
        }
        Ok(Law::Symbol(word))
    }
}

/// Parses a one-line law; the message says where it fails.
pub(crate) fn parse_law(text: &str) -> Result<Law, String> {
    let mut p = Parser {
        chars: text.chars().collect(),
        pos: 0,
        text,
    };
    let law = p.parallel()?;
    if p.peek().is_some() {
        return Err(p.at("unexpected text"));
    }
    Ok(law)
}

/// The symbols of a law, in order of appearance (with repeats).
pub(crate) fn symbols(law: &Law, out: &mut Vec<String>) {
    match law {
        Law::Symbol(s) => out.push(s.clone()),
        Law::Parallel(v) | Law::Series(v) => v.iter().for_each(|l| symbols(l, out)),
    }
}

/// Branches of a law between nodes 0 and 1; returns them and the number of nodes.
pub(crate) fn expand(law: &Law) -> (Vec<Branch>, usize) {
    let mut out = Vec::new();
    let mut next = 2;
    expand_between(law, 0, 1, &mut next, &mut out);
    (out, next)
}

fn expand_between(law: &Law, a: usize, b: usize, next: &mut usize, out: &mut Vec<Branch>) {
    match law {
        Law::Symbol(s) => out.push(Branch {
            from: a,
            to: b,
            kind: Kind::of_symbol(s).unwrap_or(Kind::Spring),
            symbol: s.clone(),
        }),
        Law::Parallel(parts) => {
            for p in parts {
                expand_between(p, a, b, next, out);
            }
        }
        Law::Series(parts) => {
            let mut left = a;
            for (i, p) in parts.iter().enumerate() {
                let right = if i + 1 == parts.len() {
                    b
                } else {
                    *next += 1;
                    *next - 1
                };
                expand_between(p, left, right, next, out);
                left = right;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_smith_wang_layouts() {
        let l = parse_law("k | series(c, b)").unwrap();
        assert_eq!(
            l,
            Law::Parallel(vec![
                Law::Symbol("k".into()),
                Law::Series(vec![Law::Symbol("c".into()), Law::Symbol("b".into())])
            ])
        );
        let (br, n) = expand(&l);
        assert_eq!(n, 3);
        assert_eq!(br.len(), 3);
        assert_eq!((br[1].from, br[1].to), (0, 2));
        assert_eq!((br[2].from, br[2].to), (2, 1));
        let (br, n) = expand(&parse_law("series(k1, (c | b), k2)").unwrap());
        assert_eq!(n, 4);
        assert_eq!(br.len(), 4);
    }

    #[test]
    fn rejects_bad_laws() {
        assert!(parse_law("k |").is_err());
        assert!(parse_law("series(k, c").is_err());
        assert!(parse_law("x | k").unwrap_err().contains("must start"));
        assert!(parse_law("k c").is_err());
    }
}
