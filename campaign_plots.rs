//! PLACEHOLDER (shadow copy only).
