//! The recorded control periods of a run as CSV, one row per period.

use crate::sim::nodes::Sample;
use std::io::Write;
use std::path::Path;

/// The CSV header of [`write_csv`].
pub const CSV_HEADER: &str =
    "t_s,state,reference_m,output_m,predicted_m,u1,u2,u3,u4,x_m,y_m,z_m,pitch_deg";

/// Writes `samples` to `path` as CSV ([`CSV_HEADER`]); the state is the bus code's name.
pub fn write_csv(path: &Path, samples: &[Sample]) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(out, "{CSV_HEADER}")?;
    for s in samples {
        let state = s.state.map_or("?".to_owned(), |st| format!("{st:?}"));
        let [u1, u2, u3, u4] = s.command;
        let [x, y, z] = s.position;
        writeln!(
            out,
            "{:.3},{state},{:.5},{:.5},{:.5},{u1:.4},{u2:.4},{u3:.4},{u4:.4},{x:.4},{y:.4},{z:.4},{:.3}",
            s.t,
            s.reference,
            s.output,
            s.predicted,
            s.pitch.to_degrees()
        )?;
    }
    out.flush()
}
