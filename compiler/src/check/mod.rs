//! Typing and VAL-style symbolic execution of grounded plans.
