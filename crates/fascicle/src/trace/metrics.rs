//! Fascicle metrics (placeholder while the tracer is brought up).
