//! The rules of FMI 2.0 chapter 2.2 that a variable table must satisfy.

use std::collections::{HashMap, HashSet};

use crate::{
    check_structured_name, Causality, DescriptionError as E, Initial, ModelDescription, ScalarVariable, VarType,
    Variability, VariableKind,
};

/// Runs every check; the first broken rule is returned.
pub(crate) fn validate(md: &ModelDescription) -> Result<(), E> {
    check_model_attributes(md)?;
    check_units(md)?;
    check_log_categories(md)?;
    check_names_and_references(md)?;
    let mut independent = 0;
    for v in &md.variables {
        check_combination(v)?;
        check_start(v)?;
        check_kind(md, v)?;
        if v.causality == Causality::Independent {
            independent += 1;
            if independent > 1 {
                return Err(E::BadIndependent(v.name.clone()));
            }
        }
    }
    Ok(())
}

fn check_model_attributes(md: &ModelDescription) -> Result<(), E> {
    let empty = |attribute, value: &str| {
        if value.trim().is_empty() {
            Err(E::BadModelAttribute { attribute, detail: "must not be empty".to_owned() })
        } else {
            Ok(())
        }
    };
    empty("modelName", &md.model_name)?;
    empty("guid", &md.guid)?;
    let id = &md.model_identifier;
    let c_identifier = id.chars().next().is_some_and(|c| c == '_' || c.is_ascii_alphabetic())
        && id.chars().all(|c| c == '_' || c.is_ascii_alphanumeric());
    if !c_identifier {
        let detail = format!("'{id}' is not a C identifier (it names the shared library and the functions)");
        return Err(E::BadModelAttribute { attribute: "modelIdentifier", detail });
    }
    Ok(())
}

fn check_units(md: &ModelDescription) -> Result<(), E> {
    let mut seen = HashSet::new();
    for u in &md.unit_definitions {
        if !seen.insert(u.name.as_str()) {
            return Err(E::DuplicateUnit(u.name.clone()));
        }
        if !u.factor.is_finite() || !u.offset.is_finite() || u.factor == 0.0 {
            return Err(E::NotFinite { name: u.name.clone(), attribute: "unit factor/offset" });
        }
    }
    Ok(())
}

fn check_log_categories(md: &ModelDescription) -> Result<(), E> {
    let mut seen = HashSet::new();
    for c in md.all_log_categories() {
        if !seen.insert(c.name.clone()) {
            return Err(E::DuplicateLogCategory(c.name));
        }
    }
    Ok(())
}

fn check_names_and_references(md: &ModelDescription) -> Result<(), E> {
    let mut names = HashSet::new();
    let mut refs: HashMap<(VarType, u32), &str> = HashMap::new();
    for v in &md.variables {
        check_structured_name(&v.name).map_err(|reason| E::BadName { name: v.name.clone(), reason })?;
        if !names.insert(v.name.as_str()) {
            return Err(E::DuplicateName(v.name.clone()));
        }
        if let Some(first) = refs.insert((v.var_type(), v.value_reference), &v.name) {
            return Err(E::DuplicateValueReference {
                var_type: v.var_type(),
                value_reference: v.value_reference,
                first: first.to_owned(),
                second: v.name.clone(),
            });
        }
    }
    Ok(())
}

/// The table of causality x variability and the allowed `initial` of spec 2.2.7.
fn check_combination(v: &ScalarVariable) -> Result<(), E> {
    use Causality as C;
    use Variability as V;
    let valid = match v.causality {
        C::Parameter | C::CalculatedParameter => matches!(v.variability, V::Fixed | V::Tunable),
        C::Input => matches!(v.variability, V::Discrete | V::Continuous),
        C::Output => matches!(v.variability, V::Constant | V::Discrete | V::Continuous),
        C::Local => true,
        C::Independent => v.variability == V::Continuous,
    };
    if !valid {
        return Err(E::BadCombination { name: v.name.clone(), causality: v.causality, variability: v.variability });
    }
    if v.variability == V::Continuous && v.var_type() != VarType::Real {
        return Err(E::ContinuousNonReal(v.name.clone()));
    }
    if v.causality == C::Independent && v.var_type() != VarType::Real {
        return Err(E::BadIndependent(v.name.clone()));
    }
    let Some(initial) = v.initial else { return Ok(()) };
    let allowed: &[Initial] = match (v.causality, v.variability) {
        (C::Input | C::Independent, _) => &[],
        (C::Parameter, _) | (_, V::Constant) => &[Initial::Exact],
        (C::CalculatedParameter, _) | (C::Local, V::Fixed | V::Tunable) => &[Initial::Approx, Initial::Calculated],
        _ => &[Initial::Exact, Initial::Approx, Initial::Calculated],
    };
    if allowed.contains(&initial) {
        Ok(())
    } else {
        Err(E::BadInitial { name: v.name.clone(), initial, causality: v.causality, variability: v.variability })
    }
}

/// Start values: required for inputs and `initial` exact/approx, forbidden for `initial`
/// calculated and the independent variable (spec 2.2.7, attribute `start`).
fn check_start(v: &ScalarVariable) -> Result<(), E> {
    let required = v.causality == Causality::Input || matches!(v.effective_initial(), Some(Initial::Exact | Initial::Approx));
    let forbidden = v.causality == Causality::Independent || v.effective_initial() == Some(Initial::Calculated);
    match (v.kind.has_start(), required, forbidden) {
        (false, true, _) => Err(E::MissingStart(v.name.clone())),
        (true, _, true) => Err(E::ForbiddenStart(v.name.clone())),
        _ => Ok(()),
    }
}

fn check_kind(md: &ModelDescription, v: &ScalarVariable) -> Result<(), E> {
    match &v.kind {
        VariableKind::Real { start, unit, min, max, nominal, derivative } => {
            for (attribute, value) in [("start", start), ("min", min), ("max", max), ("nominal", nominal)] {
                if value.is_some_and(|x| !x.is_finite()) {
                    return Err(E::NotFinite { name: v.name.clone(), attribute });
                }
            }
            if nominal.is_some_and(|x| x <= 0.0) {
                return Err(E::NotFinite { name: v.name.clone(), attribute: "nominal (positive)" });
            }
            check_range(&v.name, *start, *min, *max)?;
            check_unit(md, v, unit.as_deref())?;
            check_derivative(md, v, *derivative)
        }
        VariableKind::Integer { start, min, max } => check_range(&v.name, *start, *min, *max),
        VariableKind::Boolean { .. } | VariableKind::String { .. } => Ok(()),
    }
}

fn check_range<T: PartialOrd + Into<f64> + Copy>(
    name: &str,
    start: Option<T>,
    min: Option<T>,
    max: Option<T>,
) -> Result<(), E> {
    let fail = |detail: String| Err(E::OutOfRange { name: name.to_owned(), detail });
    let shown = |x: T| crate::readable(x.into());
    if let (Some(lo), Some(hi)) = (min, max) {
        if lo > hi {
            return fail(format!("min {} is greater than max {}", shown(lo), shown(hi)));
        }
    }
    if let (Some(s), Some(lo)) = (start, min) {
        if s < lo {
            return fail(format!("start {} is below min {}", shown(s), shown(lo)));
        }
    }
    if let (Some(s), Some(hi)) = (start, max) {
        if s > hi {
            return fail(format!("start {} is above max {}", shown(s), shown(hi)));
        }
    }
    Ok(())
}

fn check_unit(md: &ModelDescription, v: &ScalarVariable, unit: Option<&str>) -> Result<(), E> {
    match unit {
        Some(u) if !md.unit_definitions.iter().any(|d| d.name == u) => {
            Err(E::UndefinedUnit { name: v.name.clone(), unit: u.to_owned() })
        }
        _ => Ok(()),
    }
}

fn check_derivative(md: &ModelDescription, v: &ScalarVariable, derivative: Option<u32>) -> Result<(), E> {
    match derivative {
        Some(vr) if md.find(VarType::Real, vr).is_none() => {
            Err(E::BadDerivative { name: v.name.clone(), value_reference: vr })
        }
        _ => Ok(()),
    }
}
