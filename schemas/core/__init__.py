"""The contract's ground floor: the base models, the enumerations and the problem
document (RFC 9457) with its field errors.

Import from ``schemas``; the modules here are its floors."""
