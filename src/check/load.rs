//! Reading files and following imports: size limit, UTF-8 validation (a located
//! diagnostic at the first bad byte), parse once per file, import paths relative to the
//! importing file, missing files and cycles reported at the `import`'s span. Where a file's
//! text comes from is pluggable: an overlay (the editor's open buffers) first, then the disk.

use super::diagnostic::{Diagnostic, SourceFile};
use crate::syntax::{self, ast, Span};
use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Larger files are refused (curricula are hand-written; this bounds time and memory).
pub const MAX_FILE_BYTES: u64 = 16 * 1024 * 1024;

/// One file of a session.
pub(crate) struct Loaded {
    pub file: Arc<SourceFile>,
    /// `None` when the file had syntax errors (already reported).
    pub ast: Option<ast::File>,
    /// Resolved imports in written order: the file index, or `None` when it failed.
    pub imports: Vec<(Option<usize>, Span)>,
}

/// The text of a file that is not (or not only) on disk, such as an open editor buffer:
/// `Some(text)` is read instead of the disk.
pub type Overlay<'s> = &'s dyn Fn(&Path) -> Option<String>;

/// Every file read while checking, each parsed once.
#[derive(Default)]
pub(crate) struct Session<'s> {
    pub files: Vec<Loaded>,
    by_path: HashMap<PathBuf, usize>,
    pub diagnostics: Vec<Diagnostic>,
    overlay: Option<Overlay<'s>>,
}

/// Why a file could not be read, as data.
pub(crate) enum ReadError {
    Io(std::io::Error),
    TooLarge(u64),
}

pub(crate) fn describe(path: &Path, e: &ReadError) -> String {
    match e {
        ReadError::Io(e) if e.kind() == std::io::ErrorKind::NotFound => {
            format!("{}: no such file", path.display())
        }
        ReadError::Io(e) if e.kind() == std::io::ErrorKind::IsADirectory => {
            format!("{}: is a directory", path.display())
        }
        ReadError::Io(e) => format!("{}: cannot read: {e}", path.display()),
        ReadError::TooLarge(n) => format!(
            "{}: file too large ({:.1} MiB; the limit is {} MiB)",
            path.display(),
            *n as f64 / (1024.0 * 1024.0),
            MAX_FILE_BYTES / (1024 * 1024)
        ),
    }
}

fn read_limited(path: &Path) -> Result<Vec<u8>, ReadError> {
    let file = std::fs::File::open(path).map_err(ReadError::Io)?;
    let meta = file.metadata().map_err(ReadError::Io)?;
    if meta.is_dir() {
        return Err(ReadError::Io(std::io::Error::new(
            std::io::ErrorKind::IsADirectory,
            "is a directory",
        )));
    }
    let mut bytes = Vec::new();
    // `take` also bounds files whose metadata lies (pipes, /dev/zero).
    file.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(ReadError::Io)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(ReadError::TooLarge(meta.len().max(bytes.len() as u64)));
    }
    Ok(bytes)
}

impl<'s> Session<'s> {
    /// A session that reads `overlay` before the disk.
    pub fn with_overlay(overlay: Overlay<'s>) -> Session<'s> {
        Session {
            overlay: Some(overlay),
            ..Session::default()
        }
    }

    /// Load (or find) a file given its path; an error is `Err(message)` for the caller to
    /// place (at an import span, or as a root-file I/O error).
    fn load(&mut self, path: &Path) -> Result<usize, ReadError> {
        // A file not on disk (a buffer not saved yet) is known by its path alone.
        let on_disk = std::fs::canonicalize(path);
        let key = on_disk
            .as_ref()
            .map_or_else(|_| lexical(path), Clone::clone);
        if let Some(&i) = self.by_path.get(&key) {
            return Ok(i);
        }
        let buffer = self.overlay.and_then(|read| read(path));
        if let (Err(e), None) = (on_disk, &buffer) {
            return Err(ReadError::Io(e));
        }
        let bytes = match buffer {
            Some(text) if text.len() as u64 > MAX_FILE_BYTES => {
                return Err(ReadError::TooLarge(text.len() as u64))
            }
            Some(text) => text.into_bytes(),
            None => read_limited(path)?,
        };
        let index = self.files.len();
        self.by_path.insert(key, index);
        let loaded = self.decode(path.to_path_buf(), bytes);
        self.files.push(loaded);
        self.resolve_imports(index);
        Ok(index)
    }

    /// Add a root file whose text is given (not read from disk); imports are read.
    pub fn add_text(&mut self, path: &Path, text: String) -> usize {
        let index = self.files.len();
        let key = std::fs::canonicalize(path).unwrap_or_else(|_| lexical(path));
        self.by_path.insert(key, index);
        let loaded = self.decode(path.to_path_buf(), text.into_bytes());
        self.files.push(loaded);
        self.resolve_imports(index);
        index
    }

    /// Load a root file; `Err` is a one-line I/O message (also recorded as a diagnostic).
    pub fn load_root(&mut self, path: &Path) -> Result<usize, String> {
        self.load(path).map_err(|e| {
            let message = describe(path, &e);
            self.diagnostics
                .push(Diagnostic::error("kcac::io::read", message.clone()));
            message
        })
    }

    fn decode(&mut self, path: PathBuf, bytes: Vec<u8>) -> Loaded {
        let (text, bad_at) = match String::from_utf8(bytes) {
            Ok(t) => (t, None),
            Err(e) => {
                let at = e.utf8_error().valid_up_to();
                (String::from_utf8_lossy(e.as_bytes()).into_owned(), Some(at))
            }
        };
        let file = Arc::new(SourceFile::new(path, text));
        if let Some(at) = bad_at {
            self.diagnostics.push(
                Diagnostic::error("kcac::io::utf8", "this file is not valid UTF-8")
                    .at(
                        &file,
                        Span::new(at, at + '\u{FFFD}'.len_utf8()),
                        "the first invalid byte is here",
                    )
                    .with_help("save the file as UTF-8"),
            );
            return Loaded {
                file,
                ast: None,
                imports: Vec::new(),
            };
        }
        let ast = match syntax::parse(&file.text) {
            Ok(ast) => Some(ast),
            Err(errors) => {
                for e in errors {
                    let mut d = Diagnostic::error(e.code, e.message).at(&file, e.span, e.label);
                    d.help = e.help;
                    self.diagnostics.push(d);
                }
                None
            }
        };
        Loaded {
            file,
            ast,
            imports: Vec::new(),
        }
    }

    fn resolve_imports(&mut self, index: usize) {
        let Some(ast) = &self.files[index].ast else {
            return;
        };
        let wanted: Vec<(String, Span)> = ast
            .items
            .iter()
            .filter_map(|item| match &item.kind {
                ast::ItemKind::Import(i) => Some((i.path.clone(), i.path_span)),
                _ => None,
            })
            .collect();
        let file = self.files[index].file.clone();
        let dir = file
            .path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let mut imports = Vec::new();
        for (rel, span) in wanted {
            let raw = dir.join(&rel);
            // The tidy name only when it is the same file (a symlink may make `..` differ).
            let tidy = lexical(&raw);
            let same = matches!((std::fs::canonicalize(&tidy), std::fs::canonicalize(&raw)), (Ok(a), Ok(b)) if a == b);
            let path = if same { tidy } else { raw };
            let target = match self.load(&path) {
                Ok(i) => Some(i),
                Err(e) => {
                    let (code, message) = match &e {
                        ReadError::Io(io) if io.kind() == std::io::ErrorKind::NotFound => (
                            "kcac::import::missing",
                            format!("cannot import `{rel}`: {} does not exist", path.display()),
                        ),
                        _ => (
                            "kcac::import::missing",
                            format!("cannot import `{rel}`: {}", describe(&path, &e)),
                        ),
                    };
                    self.diagnostics.push(
                        Diagnostic::error(code, message)
                            .at(&file, span, "imported here")
                            .with_help("import paths are relative to the importing file"),
                    );
                    None
                }
            };
            imports.push((target, span));
        }
        self.files[index].imports = imports;
    }

    /// The files a root needs, root first then imports depth-first (each once), and the
    /// order their declarations are merged in (imports before the importer). Reports
    /// import cycles at the import that closes them.
    pub fn closure(&mut self, root: usize) -> Closure {
        let mut c = Closure {
            files: Vec::new(),
            decl_order: Vec::new(),
            complete: true,
        };
        let mut stack = Vec::new();
        self.visit(root, &mut stack, &mut c);
        c
    }

    fn visit(&mut self, f: usize, stack: &mut Vec<usize>, c: &mut Closure) {
        c.files.push(f);
        if self.files[f].ast.is_none() {
            c.complete = false;
        }
        stack.push(f);
        let imports = self.files[f].imports.clone();
        for (target, span) in imports {
            let Some(t) = target else {
                c.complete = false;
                continue;
            };
            if let Some(pos) = stack.iter().position(|&s| s == t) {
                let chain: Vec<String> = stack[pos..]
                    .iter()
                    .chain(std::iter::once(&t))
                    .map(|&i| self.files[i].file.name())
                    .collect();
                let file = self.files[f].file.clone();
                self.diagnostics.push(
                    Diagnostic::error(
                        "kcac::import::cycle",
                        format!("import cycle: {}", chain.join(" → ")),
                    )
                    .at(&file, span, "this import closes the cycle")
                    .with_help("move the shared declarations into a file that both import"),
                );
                c.complete = false;
                continue;
            }
            if c.files.contains(&t) {
                continue;
            }
            self.visit(t, stack, c);
        }
        stack.pop();
        c.decl_order.push(f);
    }
}

/// `a/./b/../c` → `a/c`, without touching the disk: the one path normaliser (imports
/// are named relative to the importer, so paths pile up `..`; messages, plans and the
/// editor show the short form). A leading `..` stays; `/..` is `/`.
pub fn lexical(path: &Path) -> PathBuf {
    use std::path::Component;
    let mut out: Vec<Component<'_>> = Vec::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => match out.last() {
                Some(Component::Normal(_)) => {
                    out.pop();
                }
                Some(Component::RootDir | Component::Prefix(_)) => {}
                _ => out.push(c),
            },
            other => out.push(other),
        }
    }
    if out.is_empty() {
        return PathBuf::from(".");
    }
    out.iter().collect()
}

/// The files of one root's program.
pub(crate) struct Closure {
    /// Root first, then imports depth-first.
    pub files: Vec<usize>,
    /// Post-order: every file after the files it imports.
    pub decl_order: Vec<usize>,
    /// False when a file failed to read or parse, or an import cycle was found.
    pub complete: bool,
}

impl Session<'_> {
    /// The name index of one root's program, taking the files' trees (the session ends).
    pub fn into_names(self, closure: &Closure) -> super::names::NameIndex {
        use super::names::{IndexedFile, NameIndex};
        let mut loaded: Vec<Option<Loaded>> = self.files.into_iter().map(Some).collect();
        let local = |f: usize| closure.files.iter().position(|&x| x == f);
        let files = closure
            .files
            .iter()
            .map(|&f| {
                let l = loaded[f].take().expect("each file once in a closure");
                IndexedFile {
                    source: l.file,
                    ast: l.ast,
                }
            })
            .collect();
        let order: Vec<usize> = closure
            .decl_order
            .iter()
            .filter_map(|&f| local(f))
            .collect();
        NameIndex::build(files, &order)
    }
}

#[cfg(test)]
mod tests {
    use super::lexical;
    use std::path::Path;

    #[test]
    fn lexical_paths() {
        let l = |s: &str| lexical(Path::new(s)).display().to_string();
        assert_eq!(l("a/b/../c"), "a/c");
        assert_eq!(l("./a/./b"), "a/b");
        assert_eq!(l("../a/../../b"), "../../b");
        assert_eq!(l("/x/../.."), "/");
        assert_eq!(l("a/.."), ".");
        assert_eq!(
            l("curricula/../curricula/reduced_base.kcac"),
            "curricula/reduced_base.kcac"
        );
    }
}
