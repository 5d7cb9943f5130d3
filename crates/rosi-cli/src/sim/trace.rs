//! The recorded control periods of a run as CSV, one row per period.

use crate::sim::nodes::Sample;
use std::io::Write;
use std::path::Path;

/// The CSV header of [`write_csv`]: time (s), the negotiation state, the lift's reference,
/// measurement and model (m), the flipper speed commands (rad/s), the chassis centre (world,
/// m) and pitch (deg, REP 103), then the simulator's true flipper angles (deg, rosi-kinematics
/// convention) and which wheels pressed on the ground or an obstacle (1 or 0), module order.
pub const CSV_HEADER: &str = "t_s,state,reference_m,output_m,predicted_m,u1,u2,u3,u4,\
x_m,y_m,z_m,pitch_deg,theta1_deg,theta2_deg,theta3_deg,theta4_deg,wheel1,wheel2,wheel3,wheel4";

/// Writes `samples` to `path` as CSV ([`CSV_HEADER`]).
pub fn write_csv(path: &Path, samples: &[Sample]) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(out, "{CSV_HEADER}")?;
    for s in samples {
        writeln!(out, "{}", row(s))?;
    }
    out.flush()
}

/// One CSV row of `s`; the state is the bus code's name, `?` where the status had none.
fn row(s: &Sample) -> String {
    let state = s.state.map_or("?".to_owned(), |st| format!("{st:?}"));
    let [u1, u2, u3, u4] = s.command;
    let [x, y, z] = s.position;
    let [t1, t2, t3, t4] = s.flippers.map(f64::to_degrees);
    let [w1, w2, w3, w4] = s.wheels_on_ground.map(u8::from);
    format!(
        "{:.3},{state},{:.5},{:.5},{:.5},{u1:.4},{u2:.4},{u3:.4},{u4:.4},{x:.4},{y:.4},{z:.4},\
         {:.3},{t1:.2},{t2:.2},{t3:.2},{t4:.2},{w1},{w2},{w3},{w4}",
        s.t,
        s.reference,
        s.output,
        s.predicted,
        s.pitch.to_degrees()
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rosi_bus::NegotiationState;

    #[test]
    fn a_row_has_a_value_for_every_column_in_the_headers_units() {
        let sample = Sample {
            t: 1.25,
            state: Some(NegotiationState::B),
            reference: 0.78,
            output: 0.5,
            predicted: f64::NAN,
            command: [0.24, 0.24, -0.1, 0.0],
            position: [1.5, 0.0, 0.3],
            pitch: -0.1,
            flippers: [0.5, -0.25, 0.0, 1.0],
            wheels_on_ground: [true, false, false, true],
        };
        let row = row(&sample);
        let fields: Vec<&str> = row.split(',').collect();
        let header: Vec<&str> = CSV_HEADER.split(',').collect();
        assert_eq!(fields.len(), header.len(), "{row}");
        let field = |name: &str| fields[header.iter().position(|h| *h == name).expect(name)];
        assert_eq!(field("state"), "B");
        assert_eq!(field("predicted_m"), "NaN");
        assert_eq!(field("pitch_deg"), "-5.730");
        assert_eq!(field("theta1_deg"), "28.65");
        assert_eq!(field("theta2_deg"), "-14.32");
        assert_eq!(field("theta4_deg"), "57.30");
        assert_eq!(field("wheel1"), "1");
        assert_eq!(field("wheel2"), "0");
        assert_eq!(field("wheel4"), "1");
    }
}
