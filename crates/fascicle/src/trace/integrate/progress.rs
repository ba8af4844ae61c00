//! The check that a line still gets somewhere.

use glam::DVec3;

use super::{Direction, Integrator, CRAWL_WINDOWS, PROGRESS_WINDOW};

/// The check, once per [`PROGRESS_WINDOW`] steps, that a line still gets somewhere.
///
/// The potential falls monotonically along a downstream line (rises upstream): a window of
/// steps without progress is a line caught at the wall, a few windows that advance less than
/// a mean edge are one crawling along it (anywhere: such a line would spend its whole step
/// budget to fail, which is what made failing lines slow), and a whole window spent next to
/// the target at its level is one that has arrived.
pub(super) struct ProgressWatch {
    /// The potential at the last check.
    checkpoint: f64,
    /// Whether the line was near the target at the last check.
    was_near: bool,
    /// Arc length at the last CRAWL_WINDOWS checks, oldest first.
    s_windows: [f64; CRAWL_WINDOWS],
}

impl Default for ProgressWatch {
    fn default() -> Self {
        Self {
            checkpoint: f64::NAN,
            was_near: false,
            s_windows: [0.0; CRAWL_WINDOWS],
        }
    }
}

impl ProgressWatch {
    /// Whether the line at `x` in `tet`, `s` along after `attempts` steps, has stalled.
    pub(super) fn stalled(
        &mut self,
        integrator: &Integrator,
        x: DVec3,
        tet: u32,
        s: f64,
        attempts: usize,
        dir: Direction,
    ) -> bool {
        let u = integrator.potential_at(x, tet);
        let near = integrator.landing_point(x, dir).is_some();
        let crawling = attempts >= CRAWL_WINDOWS * PROGRESS_WINDOW
            && s - self.s_windows[0] < integrator.locator.edge_length();
        self.s_windows.rotate_left(1);
        self.s_windows[CRAWL_WINDOWS - 1] = s;
        if attempts > 0
            && (dir.sign() * (u - self.checkpoint) <= 1e-9 * integrator.potential_span
                || crawling
                || (near && self.was_near && integrator.at_level(u, dir)))
        {
            return true;
        }
        (self.checkpoint, self.was_near) = (u, near);
        false
    }
}
