//! The machine's two FMUs as one SSP 1.0 package (System Structure and Parameterization,
//! Modelica Association, 2019): `<name>.ssp`, a zip with `SystemStructure.ssd` and the FMUs
//! under `resources/`.
//!
//! The SSD lists each FMU as a component with its outputs and its connected inputs as
//! connectors (the type from the variable table, the unit left to the FMU), connects every Real
//! output to the input of the same name in the other component (the convention every master of
//! these FMUs uses),
//! and carries the rotor's DefaultExperiment start and stop time. SSD 1.0 has no field for a
//! communication step, so the step (the controller's T2) goes into an annotation of type
//! `de.rotoramb.fixedStep`, nor for the platforms of an FMU's binaries, which go into an
//! annotation of each component of type `de.rotoramb.platforms`. Parameter values are not given: each FMU's start values apply.
//!
//! Inputs that nothing connects to (`drive.*`, `base.*`, `<b>.<ax>.I_exc`) are not exposed as
//! connectors, so they keep their start values: FMPy's SSP master (fmpy 0.3.32,
//! `fmpy.ssp.ssd.get_connections`) would bind an unconnected input connector to the source of
//! the previous connection it matched (its loop variable carries over), and sets every input
//! connector each step (0.0 when unconnected). A master that needs them sets them on the FMU.

use std::path::Path;

use crate::package::{escape, write_archive, Entry};
use crate::platform::{self, Platform};
use model_description::{Causality, ModelDescription, VariableKind};

const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const FMU_TYPE: &str = "application/x-fmu-sharedlibrary";

/// One component of the system: its name in the SSD, its model description, the .fmu file and
/// the platforms its binaries are for.
pub struct Component<'a> {
    pub name: &'a str,
    pub md: &'a ModelDescription,
    pub fmu: &'a Path,
    pub platforms: &'a [Platform],
}

impl Component<'_> {
    /// Where the FMU lies inside the .ssp.
    fn source(&self) -> String {
        let file = self.fmu.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
        format!("resources/{file}")
    }
}

/// A component's annotation of type `de.rotoramb.platforms`: each folder under `binaries/` of
/// its FMU with the target that built its library (SSD 1.0 has no field for an FMU's platforms).
fn platform_annotation(platforms: &[Platform]) -> String {
    let entries: String = platform::folders(platforms)
        .into_iter()
        .map(|(folder, p)| format!("              <Platform folder=\"{folder}\" target=\"{}\"/>\n", p.target))
        .collect();
    format!(
        "        <ssd:Annotations>\n          <ssc:Annotation type=\"de.rotoramb.platforms\">\n            \
         <Platforms xmlns=\"urn:rotoramb:platforms\">\n{entries}            </Platforms>\n          \
         </ssc:Annotation>\n        </ssd:Annotations>\n"
    )
}

fn type_element(kind: &VariableKind) -> &'static str {
    match kind {
        VariableKind::Real { .. } => "<ssc:Real/>",
        VariableKind::Integer { .. } => "<ssc:Integer/>",
        VariableKind::Boolean { .. } => "<ssc:Boolean/>",
        VariableKind::String { .. } => "<ssc:String/>",
    }
}

fn is_real(kind: &VariableKind) -> bool {
    matches!(kind, VariableKind::Real { .. })
}

/// (start component, start connector, end component, end connector) for every Real output
/// of one component that is an input of the same name (and type) of another, in component
/// and variable order.
pub fn connections<'a>(components: &[Component<'a>]) -> Vec<(&'a str, &'a str, &'a str, &'a str)> {
    let mut out = Vec::new();
    for (i, src) in components.iter().enumerate() {
        for v in src.md.variables.iter().filter(|v| v.causality == Causality::Output && is_real(&v.kind)) {
            for (j, dst) in components.iter().enumerate() {
                if i != j
                    && dst.md.variables.iter().any(|w| w.causality == Causality::Input && w.name == v.name && is_real(&w.kind))
                {
                    out.push((src.name, v.name.as_str(), dst.name, v.name.as_str()));
                }
            }
        }
    }
    out
}

/// SystemStructure.ssd for the components; `step` (if any) is recorded in an annotation.
pub fn system_structure(system: &str, components: &[Component<'_>], start: f64, stop: f64, step: Option<f64>) -> String {
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(&format!(
        "<ssd:SystemStructureDescription xmlns:ssc=\"{NS_SSC}\" xmlns:ssd=\"{NS_SSD}\" version=\"1.0\" name=\"{}\" generationTool=\"fmu-export {}\">\n",
        escape(system),
        escape(env!("CARGO_PKG_VERSION"))
    ));
    x.push_str(&format!("  <ssd:System name=\"{}\">\n    <ssd:Elements>\n", escape(system)));
    let links = connections(components);
    for c in components {
        x.push_str(&format!(
            "      <ssd:Component name=\"{}\" type=\"{FMU_TYPE}\" source=\"{}\">\n        <ssd:Connectors>\n",
            escape(c.name),
            escape(&c.source())
        ));
        for v in c.md.variables.iter() {
            let kind = match v.causality {
                Causality::Input if links.iter().any(|l| l.2 == c.name && l.3 == v.name) => "input",
                Causality::Output => "output",
                _ => continue,
            };
            x.push_str(&format!(
                "          <ssd:Connector name=\"{}\" kind=\"{kind}\">{}</ssd:Connector>\n",
                escape(&v.name),
                type_element(&v.kind)
            ));
        }
        x.push_str("        </ssd:Connectors>\n");
        x.push_str(&platform_annotation(c.platforms));
        x.push_str("      </ssd:Component>\n");
    }
    x.push_str("    </ssd:Elements>\n");
    if !links.is_empty() {
        x.push_str("    <ssd:Connections>\n");
        for (se, sc, ee, ec) in links {
            x.push_str(&format!(
                "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"/>\n",
                escape(se),
                escape(sc),
                escape(ee),
                escape(ec)
            ));
        }
        x.push_str("    </ssd:Connections>\n");
    }
    x.push_str("  </ssd:System>\n");
    x.push_str(&format!("  <ssd:DefaultExperiment startTime=\"{start:?}\" stopTime=\"{stop:?}\">"));
    match step {
        Some(h) => x.push_str(&format!(
            "\n    <ssd:Annotations>\n      <ssc:Annotation type=\"de.rotoramb.fixedStep\">\n        \
             <FixedStep xmlns=\"urn:rotoramb:fixed-step\" stepSize=\"{h:?}\"/>\n      </ssc:Annotation>\n    \
             </ssd:Annotations>\n  </ssd:DefaultExperiment>\n"
        )),
        None => x.push_str("</ssd:DefaultExperiment>\n"),
    }
    x.push_str("</ssd:SystemStructureDescription>\n");
    x
}

/// The system's DefaultExperiment from the components': the first start and stop time given
/// (0 and 1 s if none) and the smallest step size.
pub fn default_experiment(components: &[Component<'_>]) -> (f64, f64, Option<f64>) {
    let de: Vec<_> = components.iter().filter_map(|c| c.md.default_experiment).collect();
    let start = de.iter().find_map(|d| d.start_time).unwrap_or(0.0);
    let stop = de.iter().find_map(|d| d.stop_time).unwrap_or(start + 1.0);
    let step = de.iter().filter_map(|d| d.step_size).reduce(f64::min);
    (start, stop, step)
}

/// `<out_dir>/<system>.ssp` for the components, with their [`default_experiment`].
pub fn write(out_dir: &Path, system: &str, components: &[Component<'_>]) -> Result<std::path::PathBuf, String> {
    let (start, stop, step) = default_experiment(components);
    let path = out_dir.join(format!("{system}.ssp"));
    write_ssp(&path, system, components, start, stop, step)?;
    Ok(path)
}

/// Writes `out` (the .ssp): SystemStructure.ssd and each component's FMU under resources/,
/// with fixed timestamps, written beside `out` and renamed into place.
pub fn write_ssp(out: &Path, system: &str, components: &[Component<'_>], start: f64, stop: f64, step: Option<f64>) -> Result<(), String> {
    let ssd = system_structure(system, components, start, stop, step);
    let fmus = components
        .iter()
        .map(|c| std::fs::read(c.fmu).map_err(|e| format!("{}: {e}", c.fmu.display())))
        .collect::<Result<Vec<_>, _>>()?;
    let mut entries = vec![Entry::deflated("SystemStructure.ssd".to_owned(), ssd.as_bytes(), 0o644)];
    entries.extend(components.iter().zip(&fmus).map(|(c, bytes)| Entry::stored(c.source(), bytes, 0o644)));
    write_archive(out, &entries).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_description::{ScalarVariable as Sv, Variability as V};

    fn md(id: &str, vars: Vec<Sv>) -> ModelDescription {
        let mut md = ModelDescription::new(id, id, "{0}");
        md.variables = vars;
        md
    }

    #[test]
    fn connects_equal_named_real_outputs_to_inputs_and_escapes() {
        let plant = md(
            "P",
            vec![
                Sv::real("a&b.Ys", 0, Causality::Input, V::Continuous),
                Sv::real("x.Ys", 1, Causality::Output, V::Continuous),
                Sv::real("p", 2, Causality::Parameter, V::Fixed),
                Sv::real("u", 3, Causality::Input, V::Continuous),
            ],
        );
        let ctl = md(
            "C",
            vec![Sv::real("x.Ys", 0, Causality::Input, V::Continuous), Sv::real("a&b.Ys", 1, Causality::Output, V::Discrete)],
        );
        let (pf, cf) = (Path::new("/x/m-rotor.fmu"), Path::new("m-amb.fmu"));
        let platforms = [platform::LINUX64, platform::WIN64];
        let comps = [
            Component { name: "rotor", md: &plant, fmu: pf, platforms: &platforms },
            Component { name: "amb", md: &ctl, fmu: cf, platforms: &platforms[..1] },
        ];
        assert_eq!(connections(&comps), vec![("rotor", "x.Ys", "amb", "x.Ys"), ("amb", "a&b.Ys", "rotor", "a&b.Ys")]);
        let x = system_structure("m<1>", &comps, 0.0, 1.0, Some(1e-4));
        assert!(x.contains("name=\"m&lt;1&gt;\""), "{x}");
        assert!(x.contains("source=\"resources/m-rotor.fmu\""), "{x}");
        assert!(x.contains("<ssd:Connector name=\"a&amp;b.Ys\" kind=\"input\"><ssc:Real/></ssd:Connector>"), "{x}");
        assert!(!x.contains("name=\"u\""), "an unconnected input is not a connector: {x}");
        assert!(!x.contains("name=\"p\""), "parameters are not connectors: {x}");
        assert!(x.contains("<ssd:Connection startElement=\"amb\" startConnector=\"a&amp;b.Ys\" endElement=\"rotor\" endConnector=\"a&amp;b.Ys\"/>"));
        assert!(x.contains("<ssd:DefaultExperiment startTime=\"0.0\" stopTime=\"1.0\">"), "{x}");
        assert!(x.contains("stepSize=\"0.0001\""), "{x}");
        let rotor = &x[x.find("name=\"rotor\"").expect("rotor")..x.find("name=\"amb\"").expect("amb")];
        assert!(rotor.contains("<Platform folder=\"linux64\" target=\"x86_64-unknown-linux-gnu\"/>"), "{rotor}");
        assert!(rotor.contains("<Platform folder=\"win64\" target=\"x86_64-pc-windows-gnu\"/>"), "{rotor}");
        assert_eq!(x.matches("<Platform folder=").count(), 3, "{x}");
    }
}
