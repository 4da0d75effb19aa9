//! The checker's name index of a buffer (`check::names`: the same files, imports and
//! open-buffer overlay the diagnostics come from, so navigation and errors cannot
//! disagree), with each file's line index for LSP positions.

use super::text::LineIndex;
pub use crate::check::names::{effective_reward, NameIndex, NameKind};
use crate::syntax::Span;
use std::ops::Deref;
use std::path::Path;

#[derive(Debug)]
pub struct Symbols {
    names: NameIndex,
    lines: Vec<LineIndex>,
}

impl Symbols {
    pub fn new(names: NameIndex) -> Symbols {
        let lines = (names.files.iter())
            .map(|f| LineIndex::new(&f.source.text))
            .collect();
        Symbols { names, lines }
    }

    /// The LSP range of a span of file `f`.
    pub fn range(&self, f: usize, span: Span) -> lsp_types::Range {
        self.lines[f].range(self.text(f), span.start, span.end)
    }

    pub fn text(&self, f: usize) -> &str {
        &self.names.files[f].source.text
    }

    pub fn path(&self, f: usize) -> &Path {
        &self.names.files[f].source.path
    }
}

impl Deref for Symbols {
    type Target = NameIndex;
    fn deref(&self) -> &NameIndex {
        &self.names
    }
}
