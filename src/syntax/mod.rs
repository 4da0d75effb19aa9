//! TODO(owner of this module): see HACKING.md.
