//! Length and plane-angle units of each representation context.

use super::{Ctx, MapResult};
use crate::arena::{Entity, Slot};
use std::collections::HashMap;

/// Units of one representation context.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ContextUnits {
    pub length_name: String,
    /// Metres per length unit.
    pub length_si: f64,
    pub angle_name: String,
    /// Radians per plane-angle unit.
    pub angle_si: f64,
    pub length_declared: bool,
}

impl Default for ContextUnits {
    fn default() -> Self {
        ContextUnits {
            length_name: "millimetre".into(),
            length_si: 1e-3,
            angle_name: "radian".into(),
            angle_si: 1.0,
            length_declared: false,
        }
    }
}

/// Units of every context in the file, and the one chosen for the model.
pub(crate) struct Units {
    by_context: HashMap<Slot, ContextUnits>,
    pub model: ContextUnits,
}

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Length,
    Angle,
    Other,
}

fn si_prefix(p: &str) -> Option<f64> {
    Some(match p.to_ascii_uppercase().as_str() {
        "EXA" => 1e18,
        "PETA" => 1e15,
        "TERA" => 1e12,
        "GIGA" => 1e9,
        "MEGA" => 1e6,
        "KILO" => 1e3,
        "HECTO" => 1e2,
        "DECA" => 1e1,
        "DECI" => 1e-1,
        "CENTI" => 1e-2,
        "MILLI" => 1e-3,
        "MICRO" => 1e-6,
        "NANO" => 1e-9,
        "PICO" => 1e-12,
        "FEMTO" => 1e-15,
        "ATTO" => 1e-18,
        _ => return None,
    })
}

/// Reads one unit: its kind, SI factor and name.
fn unit(e: Entity<'_, '_>, depth: u32) -> MapResult<(Kind, f64, String)> {
    if depth > 8 {
        return Err("unit definition nested too deeply".into());
    }
    let mut kind = if e.is("LENGTH_UNIT") {
        Kind::Length
    } else if e.is("PLANE_ANGLE_UNIT") {
        Kind::Angle
    } else {
        Kind::Other
    };
    if let Some(si) = e.part("SI_UNIT") {
        // SI_UNIT(prefix, name) in a complex instance; a simple SI_UNIT(*, prefix, name) too.
        let n = si.len();
        let prefix = si.get(n.saturating_sub(2)).and_then(|p| p.enumeration());
        let name = si.get(n.saturating_sub(1)).and_then(|p| p.enumeration()).unwrap_or("");
        let f = prefix.map_or(Some(1.0), si_prefix).ok_or_else(|| format!("unknown SI prefix {prefix:?}"))?;
        let base = name.to_ascii_uppercase();
        if kind == Kind::Other {
            kind = match base.as_str() {
                "METRE" => Kind::Length,
                "RADIAN" => Kind::Angle,
                _ => Kind::Other,
            };
        }
        let label = format!("{}{}", prefix.unwrap_or("").to_ascii_lowercase(), base.to_ascii_lowercase());
        return Ok((kind, f, label));
    }
    if let Some(cb) = e.part("CONVERSION_BASED_UNIT") {
        let name = cb.get(0).and_then(|p| p.string()).unwrap_or_default();
        let m = super::deref(cb.get(1), "conversion factor")?;
        let args = m.parts().find(|(n, _)| n.ends_with("MEASURE_WITH_UNIT"));
        let (mname, margs) = args.ok_or("conversion factor is not a MEASURE_WITH_UNIT")?;
        let value = super::real(margs.get(0), "conversion value")?;
        let base = super::deref(margs.get(1), "conversion base unit")?;
        let (bkind, bf, _) = unit(base, depth + 1)?;
        if kind == Kind::Other {
            kind = if mname.starts_with("LENGTH") {
                Kind::Length
            } else if mname.starts_with("PLANE_ANGLE") {
                Kind::Angle
            } else {
                bkind
            };
        }
        return Ok((kind, value * bf, name.to_ascii_lowercase()));
    }
    Err("unit is neither an SI_UNIT nor a CONVERSION_BASED_UNIT".into())
}

impl Units {
    pub fn collect(cx: &mut Ctx<'_, '_>) -> Units {
        let ar = cx.ar;
        let mut by_context = HashMap::new();
        for e in ar.of_type("GLOBAL_UNIT_ASSIGNED_CONTEXT") {
            let Some(gua) = e.part("GLOBAL_UNIT_ASSIGNED_CONTEXT") else { continue };
            let mut u = ContextUnits::default();
            if let Some(list) = gua.get(0).and_then(|p| p.list()) {
                for p in list.iter() {
                    let Some(ue) = p.entity() else {
                        cx.warn(e, "unit reference does not resolve");
                        continue;
                    };
                    match unit(ue, 0) {
                        Ok((Kind::Length, f, name)) if f > 0.0 && f.is_finite() => {
                            u.length_si = f;
                            u.length_name = name;
                            u.length_declared = true;
                        }
                        Ok((Kind::Angle, f, name)) if f > 0.0 && f.is_finite() => {
                            u.angle_si = f;
                            u.angle_name = name;
                        }
                        Ok(_) => {}
                        Err(m) => cx.warn(ue, m),
                    }
                }
            }
            by_context.insert(e.slot(), u);
        }
        Units { by_context, model: ContextUnits::default() }
    }

    /// Units of a context (the default when it declares none).
    pub fn of_context(&self, ctx: Option<Slot>) -> ContextUnits {
        ctx.and_then(|c| self.by_context.get(&c)).cloned().unwrap_or_default()
    }

    pub fn model_units(&self) -> nurbs::Units {
        let m = &self.model;
        nurbs::Units {
            length: nurbs::Unit { name: m.length_name.clone(), si_factor: m.length_si },
            plane_angle: nurbs::Unit { name: m.angle_name.clone(), si_factor: m.angle_si },
            length_declared: m.length_declared,
        }
    }
}
