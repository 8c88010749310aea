//! The `.nsv` language: scenes, plans, tests and vocabulary declarations.
//! See `grammar/nsv.md` for the syntax.
