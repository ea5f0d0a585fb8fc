//! `modelDescription.xml` (FMI 3.0, co-simulation) of the plant FMU for one scenario.

use std::fmt::Write as _;

use hmc_messages::scenario::Scenario;

use crate::variables::{outputs, variables, Role, UNITS};
use crate::FmiVersion;

/// Escape text for an XML attribute value.
fn xml(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c => o.push(c),
        }
    }
    o
}

/// The model description for the plant of `scenario` (its exchange interval is the default step size, its
/// duration the default stop time), for FMI `version`.
pub fn model_description(scenario: &Scenario, version: FmiVersion) -> String {
    let mut x = String::new();
    let h = scenario.run.exchange_interval;
    let v3 = version == FmiVersion::V3;
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let token = if v3 { "instantiationToken" } else { "guid" };
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="{}" modelName="{}" {token}="{}" description="{}" author="hmc-cosim" version="{}" license="Apache-2.0" generationTool="hmc export-fmu (hmc-cosim {})" variableNamingConvention="flat"{}>"#,
        version.name(),
        xml(crate::MODEL_NAME),
        xml(&crate::instantiation_token()),
        xml(&format!(
            "The 6-DOF blade-installation plant with its wind model (hmc-cosim, van der Bend 2023), scenario \
             '{}', configuration '{}'. Inputs are actuator references (controller/command), held over each step; \
             outputs are the plant state after the step (plant/state) and the wind loads on it (wind/loads). Steps \
             are whole multiples of the exchange interval {h} s. See docs/fmi.md.",
            scenario.run.name,
            scenario.plant.configuration.name()
        )),
        env!("CARGO_PKG_VERSION"),
        env!("CARGO_PKG_VERSION"),
        if v3 { "" } else { r#" numberOfEventIndicators="0""# },
    );
    if v3 {
        let _ = writeln!(
            x,
            r#"  <CoSimulation modelIdentifier="{}" canHandleVariableCommunicationStepSize="false" canGetAndSetFMUState="true" canSerializeFMUState="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" hasEventMode="false" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false"/>"#,
            crate::MODEL_IDENTIFIER
        );
    } else {
        let _ = writeln!(
            x,
            r#"  <CoSimulation modelIdentifier="{}" canHandleVariableCommunicationStepSize="false" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>"#,
            crate::MODEL_IDENTIFIER
        );
    }
    let _ = writeln!(x, "  <UnitDefinitions>");
    for (name, [kg, m, s, rad]) in UNITS {
        let mut base = String::new();
        for (k, e) in [("kg", kg), ("m", m), ("s", s), ("rad", rad)] {
            if e != 0 {
                let _ = write!(base, r#" {k}="{e}""#);
            }
        }
        let _ = writeln!(x, r#"    <Unit name="{}"><BaseUnit{base}/></Unit>"#, xml(name));
    }
    let _ = writeln!(x, "  </UnitDefinitions>");
    let _ = writeln!(x, "  <LogCategories>");
    for (name, what) in crate::LOG_CATEGORIES {
        let _ = writeln!(x, r#"    <Category name="{name}" description="{}"/>"#, xml(what));
    }
    let _ = writeln!(x, "  </LogCategories>");
    let _ =
        writeln!(x, r#"  <DefaultExperiment startTime="0" stopTime="{:?}" stepSize="{h:?}"/>"#, scenario.run.duration);
    let _ = writeln!(x, "  <ModelVariables>");
    for v in variables() {
        let (causality, initial, start) = match v.role {
            Role::Independent => ("independent", "", ""),
            Role::Input(_) => ("input", "", r#" start="0""#),
            Role::Output(_) => ("output", r#" initial="calculated""#, ""),
        };
        let head = format!(
            r#"name="{}" valueReference="{}" description="{}" causality="{causality}" variability="continuous""#,
            xml(v.name),
            v.vr,
            xml(v.description)
        );
        if v3 {
            let _ = writeln!(x, r#"    <Float64 {head}{initial} unit="{}"{start}/>"#, xml(v.unit));
        } else {
            let _ = writeln!(
                x,
                r#"    <ScalarVariable {head}{initial}><Real unit="{}"{start}/></ScalarVariable>"#,
                xml(v.unit)
            );
        }
    }
    let _ = writeln!(x, "  </ModelVariables>");
    // Outputs depend on the state only: the inputs act over the next step (no direct feed-through).
    let _ = writeln!(x, "  <ModelStructure>");
    if v3 {
        for v in outputs() {
            let _ = writeln!(x, r#"    <Output valueReference="{}" dependencies=""/>"#, v.vr);
        }
        for v in outputs() {
            let _ = writeln!(x, r#"    <InitialUnknown valueReference="{}" dependencies=""/>"#, v.vr);
        }
    } else {
        // FMI 2.0 names variables by their 1-based index in <ModelVariables> (= value reference + 1).
        for section in ["Outputs", "InitialUnknowns"] {
            let _ = writeln!(x, "    <{section}>");
            for v in outputs() {
                let _ = writeln!(x, r#"      <Unknown index="{}" dependencies=""/>"#, v.vr + 1);
            }
            let _ = writeln!(x, "    </{section}>");
        }
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_description_lists_every_variable_once_with_its_unit() {
        let s = Scenario::default();
        for version in [FmiVersion::V2, FmiVersion::V3] {
            let d = model_description(&s, version);
            for v in variables() {
                let tag = format!(r#"name="{}" valueReference="{}""#, v.name, v.vr);
                assert_eq!(d.matches(&tag).count(), 1, "{tag}");
            }
            assert!(d.contains(&format!(r#"fmiVersion="{}""#, version.name())));
            assert!(d.contains(&format!(r#"modelIdentifier="{}""#, crate::MODEL_IDENTIFIER)));
            assert!(d.contains(&format!(r#"="{}""#, crate::instantiation_token())));
            assert!(d.contains(r#"stepSize="0.01""#), "{d}");
        }
        let d3 = model_description(&s, FmiVersion::V3);
        assert_eq!(d3.matches("<Output ").count(), outputs().count());
        let d2 = model_description(&s, FmiVersion::V2);
        assert_eq!(d2.matches("<Unknown ").count(), 2 * outputs().count());
        assert_eq!(xml(r#"a<"b">&'"#), "a&lt;&quot;b&quot;&gt;&amp;&apos;");
    }
}
