//! LiPo battery pack (seed 002 §2.3): open-circuit voltage from a per-cell table vs state of
//! charge, internal-resistance sag `V = n·OCV(SoC) − R_int I`, charge counted from the
//! current `I = Σ (ESC input currents) + avionics`.

use super::airframe::{Airframe, OCV_TABLE_MAX};

/// What a battery monitor reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatteryStatus {
    /// [V] terminal voltage (with sag).
    pub voltage_v: f64,
    /// [A] current drawn from the pack.
    pub current_a: f64,
    /// [mAh] charge drawn since start.
    pub consumed_mah: f64,
    /// Remaining state of charge, 0..1.
    pub remaining: f64,
    /// Cells in series.
    pub cells: u8,
}

/// PX4 SITL's accelerated battery (its battery simulator, `SIM_BAT_DRAIN` /
/// `SIM_BAT_MIN_PCT`): instead of counting the charge drawn, the state of charge falls
/// linearly from full to empty in `drain_s` while the vehicle is armed, never below
/// `min_soc`, and is back to full whenever it is disarmed. Voltage still follows the
/// pack's OCV table at that state of charge, with the sag of the current drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimDrain {
    /// [s] full to empty (SIM_BAT_DRAIN), > 0.
    pub drain_s: f64,
    /// Lowest state of charge 0..1 (SIM_BAT_MIN_PCT / 100).
    pub min_soc: f64,
}

/// Battery constants (fixed-size table: no allocation in the step).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatteryConst {
    cells: f64,
    inv_capacity: f64,
    /// [Ω] internal resistance.
    pub r_int_ohm: f64,
    /// [A] avionics current.
    pub avionics_a: f64,
    soc: [f64; OCV_TABLE_MAX],
    ocv: [f64; OCV_TABLE_MAX],
    /// slope of segment j (between points j and j+1) [V per unit SoC]
    slope: [f64; OCV_TABLE_MAX],
    n: usize,
    cells_u8: u8,
}

/// Battery state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BatteryState {
    /// [mAh] consumed.
    pub consumed_mah: f64,
    /// [A] last current.
    pub current_a: f64,
    /// [V] last terminal voltage.
    pub voltage_v: f64,
    /// Table segment of the last OCV lookup (the search starts there: the state of charge
    /// moves by far less than a segment per step). Only a hint: any value gives the same
    /// voltage.
    ocv_segment: usize,
}

impl BatteryConst {
    /// From the airframe.
    pub fn new(a: &Airframe) -> BatteryConst {
        let b = &a.battery;
        let n = b.ocv_soc.len().min(OCV_TABLE_MAX);
        let mut soc = [0.0; OCV_TABLE_MAX];
        let mut ocv = [0.0; OCV_TABLE_MAX];
        soc[..n].copy_from_slice(&b.ocv_soc[..n]);
        ocv[..n].copy_from_slice(&b.ocv_v_per_cell[..n]);
        let mut slope = [0.0; OCV_TABLE_MAX];
        for j in 0..n.saturating_sub(1) {
            slope[j] = (ocv[j + 1] - ocv[j]) / (soc[j + 1] - soc[j]);
        }
        BatteryConst {
            slope,
            cells: f64::from(b.cells),
            inv_capacity: 1.0 / b.capacity_mah,
            r_int_ohm: b.internal_resistance_ohm,
            avionics_a: b.avionics_current_a,
            soc,
            ocv,
            n,
            cells_u8: b.cells,
        }
    }

    /// State of charge 0..1.
    #[inline]
    pub fn soc(&self, s: &BatteryState) -> f64 {
        (1.0 - s.consumed_mah * self.inv_capacity).clamp(0.0, 1.0)
    }

    /// [V] open-circuit voltage of the pack.
    #[inline]
    pub fn ocv_v(&self, s: &BatteryState) -> f64 {
        self.cells * self.ocv_per_cell_v_from(self.soc(s), s.ocv_segment).0
    }

    /// [V] per-cell open-circuit voltage at state of charge `x`: the same interpolation as
    /// `airframe::ocv_lookup` (bit for bit), searched from the full end of the table.
    #[cfg(test)]
    fn ocv_per_cell_v(&self, x: f64) -> f64 {
        self.ocv_per_cell_v_from(x, self.n.saturating_sub(1)).0
    }

    /// [`Self::ocv_per_cell_v`] with the segment search started at `hint`; also returns the
    /// segment found (the next hint). For a monotone table the result does not depend on
    /// the hint; a step that stays in its segment costs two comparisons.
    #[inline(always)]
    fn ocv_per_cell_v_from(&self, x: f64, hint: usize) -> (f64, usize) {
        let n = self.n;
        if n == 0 {
            return (0.0, hint);
        }
        let (xs, ys) = (&self.soc, &self.ocv);
        if x <= xs[0] {
            return (ys[0], hint);
        }
        if x > xs[n - 1] || x.is_nan() {
            return (ys[n - 1], hint);
        }
        // smallest j >= 1 with x <= xs[j] (exists: x <= xs[n - 1]), walking from the hint
        let mut j = hint.clamp(1, n - 1);
        while j > 1 && x <= xs[j - 1] {
            j -= 1;
        }
        while x > xs[j] {
            j += 1;
        }
        let t = (x - xs[j - 1]) / (xs[j] - xs[j - 1]);
        (ys[j - 1] + t * (ys[j] - ys[j - 1]), j)
    }

    /// Draw current `i_a` [A] (avionics included by the caller) for `dt` [s]: updates the
    /// charge and the terminal voltage.
    #[inline(always)]
    pub fn draw(&self, s: &mut BatteryState, i_a: f64, dt: f64) {
        s.current_a = i_a;
        s.consumed_mah += i_a * dt * (1.0 / 3.6); // A s -> mAh
        let (ocv_cell, seg) = self.ocv_per_cell_v_from(self.soc(s), s.ocv_segment);
        s.ocv_segment = seg;
        s.voltage_v = (self.cells * ocv_cell - self.r_int_ohm * i_a).max(0.0);
    }

    /// [`Self::draw`] under PX4 SITL's accelerated drain `d`: the state of charge falls by
    /// `dt / drain_s` while `armed` (floored at `min_soc`), and is full while disarmed.
    pub fn draw_drained(&self, s: &mut BatteryState, i_a: f64, dt: f64, d: &SimDrain, armed: bool) {
        let soc = if armed {
            (self.soc(s) - dt / d.drain_s).max(d.min_soc)
        } else {
            1.0
        };
        // the floor may sit above the present charge (SIM_BAT_MIN_PCT raised in flight)
        let soc = soc.clamp(0.0, 1.0);
        s.consumed_mah = (1.0 - soc) / self.inv_capacity;
        s.current_a = i_a;
        let (ocv_cell, seg) = self.ocv_per_cell_v_from(soc, s.ocv_segment);
        s.ocv_segment = seg;
        s.voltage_v = (self.cells * ocv_cell - self.r_int_ohm * i_a).max(0.0);
    }

    /// Status report.
    pub fn status(&self, s: &BatteryState) -> BatteryStatus {
        BatteryStatus {
            voltage_v: s.voltage_v,
            current_a: s.current_a,
            consumed_mah: s.consumed_mah,
            remaining: self.soc(s),
            cells: self.cells_u8,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sag_and_charge_count() {
        let a = Airframe::x650();
        let c = BatteryConst::new(&a);
        let mut s = BatteryState::default();
        c.draw(&mut s, 10.0, 36.0); // 10 A for 36 s = 100 mAh
        assert!((s.consumed_mah - 100.0).abs() < 1e-9);
        let expect = c.ocv_v(&s) - 0.02 * 10.0;
        assert!((s.voltage_v - expect).abs() < 1e-12);
        assert!((c.status(&s).remaining - (1.0 - 100.0 / a.battery.capacity_mah)).abs() < 1e-12);
    }

    #[test]
    fn sim_drain_is_linear_while_armed_floored_and_full_when_disarmed() {
        let a = Airframe::x650();
        let c = BatteryConst::new(&a);
        let mut s = BatteryState::default();
        let d = SimDrain {
            drain_s: 100.0,
            min_soc: 0.5,
        };
        for _ in 0..10_000 {
            c.draw_drained(&mut s, 20.0, 0.001, &d, true); // 10 s at 20 A
        }
        let st = c.status(&s);
        assert!((st.remaining - 0.9).abs() < 1e-9, "{}", st.remaining);
        assert!((st.consumed_mah - 0.1 * a.battery.capacity_mah).abs() < 1e-6);
        let expect = c.ocv_v(&s) - c.r_int_ohm * 20.0;
        assert!((s.voltage_v - expect).abs() < 1e-12);
        for _ in 0..100 {
            c.draw_drained(&mut s, 20.0, 1.0, &d, true);
        }
        assert_eq!(c.status(&s).remaining, 0.5, "floored at SIM_BAT_MIN_PCT");
        c.draw_drained(&mut s, 0.5, 0.001, &d, false);
        assert_eq!(c.status(&s).remaining, 1.0, "disarmed: full again");
    }

    #[test]
    fn ocv_search_from_the_top_matches_the_airframe_lookup_exactly() {
        let a = Airframe::x650();
        let c = BatteryConst::new(&a);
        let (xs, ys) = (&a.battery.ocv_soc, &a.battery.ocv_v_per_cell);
        for k in -20..=1020 {
            let x = k as f64 * 1e-3;
            let want = super::super::airframe::ocv_lookup(xs, ys, x);
            assert_eq!(c.ocv_per_cell_v(x).to_bits(), want.to_bits(), "soc {x}");
        }
        for &x in xs.iter() {
            let want = super::super::airframe::ocv_lookup(xs, ys, x);
            assert_eq!(c.ocv_per_cell_v(x).to_bits(), want.to_bits(), "node {x}");
        }
        // any starting segment gives the same bits
        for k in -20..=1020 {
            let x = k as f64 * 1e-3;
            let want = c.ocv_per_cell_v(x).to_bits();
            for hint in 0..xs.len() + 2 {
                assert_eq!(
                    c.ocv_per_cell_v_from(x, hint).0.to_bits(),
                    want,
                    "{x} {hint}"
                );
            }
        }
        let nan = c.ocv_per_cell_v(f64::NAN);
        assert_eq!(nan, super::super::airframe::ocv_lookup(xs, ys, f64::NAN));
    }
}
