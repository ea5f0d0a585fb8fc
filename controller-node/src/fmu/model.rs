//! The parts of an FMU's `modelDescription.xml` the controller node needs (FMI 2.0 and 3.0 co-simulation).

use std::collections::BTreeMap;

use super::FmuError;

/// The FMI version of an FMU (`fmiVersion`), which selects the C API the controller node binds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0: `<ScalarVariable>` with `<Real>`/`<Integer>`/`<Boolean>`, `fmi2*` functions.
    V2,
    /// FMI 3.0: `<Float64>`/`<Int32>`/`<Boolean>`/… elements, `fmi3*` functions.
    V3,
}

impl FmiVersion {
    /// The C API's function-name prefix (`fmi2`, `fmi3`), used in messages.
    pub fn prefix(self) -> &'static str {
        match self {
            FmiVersion::V2 => "fmi2",
            FmiVersion::V3 => "fmi3",
        }
    }

    /// The name of a variable type in this version's model description.
    pub fn type_name(self, ty: VarType) -> &'static str {
        match (self, ty) {
            (FmiVersion::V2, VarType::Real) => "Real",
            (FmiVersion::V2, VarType::Integer) => "Integer",
            (FmiVersion::V3, VarType::Real) => "Float64",
            (FmiVersion::V3, VarType::Integer) => "Int32",
            (_, VarType::Boolean) => "Boolean",
            (_, VarType::String) => "String",
            (_, VarType::Other) => "another type",
        }
    }
}

/// FMI type of a scalar variable, as the controller node sets and gets it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    /// FMI 2.0 `<Real>`, FMI 3.0 `<Float64>`
    Real,
    /// FMI 2.0 `<Integer>` or `<Enumeration>`, FMI 3.0 `<Int32>`
    Integer,
    /// `<Boolean>`
    Boolean,
    /// `<String>` (not supported in the mapping)
    String,
    /// FMI 3.0 `Float32`, `Int8`…`UInt64` but `Int32`, `Enumeration`, `Binary`, `Clock` (not supported in the
    /// mapping; [`Variable::type_name`] has the element name)
    Other,
}

/// One variable: FMI 2.0 `<ScalarVariable>`, FMI 3.0 `<Float64>`, `<Int32>`, ….
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// `name`
    pub name: String,
    /// `valueReference`
    pub value_reference: u32,
    /// `causality` (default `local`)
    pub causality: String,
    /// `variability` (default `continuous`)
    pub variability: String,
    /// The type.
    pub ty: VarType,
    /// The type element's name as written (`Real`, `Float64`, `UInt16`, …).
    pub type_name: String,
    /// FMI 3.0: the variable has `<Dimension>` elements (an array; the mapping takes scalars only).
    pub array: bool,
    /// `unit` of a Real/Float64, when declared.
    pub unit: Option<String>,
}

/// What the controller node reads from `modelDescription.xml`.
#[derive(Debug, Clone)]
pub struct ModelDescription {
    /// `fmiVersion` as written.
    pub fmi_version: String,
    /// The FMI version it selects.
    pub version: FmiVersion,
    /// `modelName`
    pub model_name: String,
    /// FMI 2.0 `guid`, FMI 3.0 `instantiationToken`: passed to the instantiate call.
    pub instantiation_token: String,
    /// `<CoSimulation modelIdentifier>`: the shared library's base name.
    pub model_identifier: String,
    /// `<CoSimulation canHandleVariableCommunicationStepSize>`
    pub variable_step: bool,
    /// Variables by name.
    pub variables: BTreeMap<String, Variable>,
}

/// FMI 2.0 type element of a `<ScalarVariable>`.
fn fmi2_type(name: &str) -> Option<VarType> {
    Some(match name {
        "Real" => VarType::Real,
        "Integer" | "Enumeration" => VarType::Integer,
        "Boolean" => VarType::Boolean,
        "String" => VarType::String,
        _ => return None,
    })
}

/// FMI 3.0 variable element under `<ModelVariables>`.
fn fmi3_type(name: &str) -> Option<VarType> {
    Some(match name {
        "Float64" => VarType::Real,
        "Int32" => VarType::Integer,
        "Boolean" => VarType::Boolean,
        "String" => VarType::String,
        "Float32" | "Int8" | "UInt8" | "Int16" | "UInt16" | "UInt32" | "Int64" | "UInt64" | "Enumeration"
        | "Binary" | "Clock" => VarType::Other,
        _ => return None,
    })
}

impl ModelDescription {
    /// Parse the XML text of `modelDescription.xml`.
    pub fn parse(xml: &str) -> Result<Self, FmuError> {
        let bad = |m: String| FmuError::ModelDescription(m);
        let doc = roxmltree::Document::parse(xml).map_err(|e| bad(format!("not well-formed XML: {e}")))?;
        let root = doc.root_element();
        if root.tag_name().name() != "fmiModelDescription" {
            return Err(bad(format!("root element is <{}>, not <fmiModelDescription>", root.tag_name().name())));
        }
        let fmi_version = root.attribute("fmiVersion").unwrap_or("").to_string();
        let version = if fmi_version.starts_with("2.") {
            FmiVersion::V2
        } else if fmi_version.starts_with("3.") {
            FmiVersion::V3
        } else {
            return Err(FmuError::Unsupported(format!(
                "fmiVersion = \"{fmi_version}\": the controller node loads FMI 2.0 and 3.0 co-simulation FMUs \
                 (export as FMI 2.0 or 3.0)"
            )));
        };
        let token_attr = match version {
            FmiVersion::V2 => "guid",
            FmiVersion::V3 => "instantiationToken",
        };
        let instantiation_token =
            root.attribute(token_attr).ok_or_else(|| bad(format!("no {token_attr} attribute")))?.to_string();
        let model_name = root.attribute("modelName").unwrap_or("").to_string();
        let cs = root.children().find(|n| n.has_tag_name("CoSimulation")).ok_or_else(|| {
            FmuError::Unsupported(
                "no <CoSimulation> element: this is a model-exchange-only FMU; export a co-simulation FMU \
                 (docs/fmi.md)"
                    .into(),
            )
        })?;
        let model_identifier = cs
            .attribute("modelIdentifier")
            .filter(|s| !s.is_empty())
            .ok_or_else(|| bad("<CoSimulation> has no modelIdentifier".into()))?
            .to_string();
        if model_identifier.contains(['/', '\\']) || model_identifier.contains("..") {
            return Err(bad(format!("modelIdentifier \"{model_identifier}\" is not a file base name")));
        }
        let variable_step = cs.attribute("canHandleVariableCommunicationStepSize") == Some("true");
        let mut variables = BTreeMap::new();
        if let Some(mv) = root.children().find(|n| n.has_tag_name("ModelVariables")) {
            for el in mv.children().filter(|n| n.is_element()) {
                // FMI 2.0: <ScalarVariable name …><Real …/></ScalarVariable>; FMI 3.0: <Float64 name …/>.
                let (type_el, ty) = match version {
                    FmiVersion::V2 if el.has_tag_name("ScalarVariable") => {
                        let t = el.children().find(|n| n.is_element());
                        (t, t.and_then(|t| fmi2_type(t.tag_name().name())))
                    }
                    FmiVersion::V2 => continue,
                    FmiVersion::V3 => (Some(el), fmi3_type(el.tag_name().name())),
                };
                let name = el.attribute("name").ok_or_else(|| bad("a model variable has no name".into()))?.to_string();
                let vr: u32 = el
                    .attribute("valueReference")
                    .and_then(|v| v.trim().parse().ok())
                    .ok_or_else(|| bad(format!("variable \"{name}\" has no valid valueReference")))?;
                let type_name = type_el.map(|n| n.tag_name().name().to_string());
                let Some(ty) = ty else {
                    return Err(bad(format!("variable \"{name}\" has no known type element ({type_name:?})")));
                };
                let unit = if ty == VarType::Real { type_el.and_then(|n| n.attribute("unit")) } else { None };
                let default_variability = match (version, ty) {
                    (FmiVersion::V3, t) if t != VarType::Real => "discrete",
                    _ => "continuous",
                };
                variables.insert(
                    name.clone(),
                    Variable {
                        name,
                        value_reference: vr,
                        causality: el.attribute("causality").unwrap_or("local").to_string(),
                        variability: el.attribute("variability").unwrap_or(default_variability).to_string(),
                        ty,
                        type_name: type_name.unwrap_or_default(),
                        array: version == FmiVersion::V3 && el.children().any(|n| n.has_tag_name("Dimension")),
                        unit: unit.map(str::to_string),
                    },
                );
            }
        }
        Ok(Self { fmi_version, version, model_name, instantiation_token, model_identifier, variable_step, variables })
    }

    /// The variable `name` with the given causality and type, or an error that says what is there instead.
    pub fn variable(&self, name: &str, causality: &str, ty: Option<VarType>, key: &str) -> Result<&Variable, FmuError> {
        let v = self.variables.get(name).ok_or_else(|| {
            let candidates: Vec<&str> =
                self.variables.values().filter(|v| v.causality == causality).map(|v| v.name.as_str()).collect();
            FmuError::Mapping(format!(
                "{key}: the FMU has no variable \"{name}\" (its {causality}s: {})",
                if candidates.is_empty() { "none".to_string() } else { candidates.join(", ") }
            ))
        })?;
        if v.causality != causality {
            return Err(FmuError::Mapping(format!(
                "{key}: FMU variable \"{name}\" has causality \"{}\", not \"{causality}\"",
                v.causality
            )));
        }
        if v.array {
            return Err(FmuError::Mapping(format!(
                "{key}: FMU variable \"{name}\" is an array (<Dimension>); the mapping takes scalar variables"
            )));
        }
        if let Some(t) = ty {
            if v.ty != t {
                return Err(FmuError::Mapping(format!(
                    "{key}: FMU variable \"{name}\" is {}, not {}",
                    v.type_name,
                    self.version.type_name(t)
                )));
            }
        }
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{1}">
  <CoSimulation modelIdentifier="m" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="1" causality="input" variability="continuous"><Real start="0" unit="m"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="2" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="k" valueReference="3" causality="parameter" variability="fixed"><Boolean start="true"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;

    #[test]
    fn variables_are_read_and_wrong_ones_are_named() {
        let md = ModelDescription::parse(XML).unwrap();
        assert_eq!(md.model_identifier, "m");
        assert!(md.variable_step);
        let u = md.variable("u", "input", Some(VarType::Real), "k").unwrap();
        assert_eq!((u.value_reference, u.unit.as_deref()), (1, Some("m")));
        let e = md.variable("v", "input", Some(VarType::Real), "inputs.v").unwrap_err().to_string();
        assert!(e.contains("no variable \"v\"") && e.contains("inputs: u"), "{e}");
        let e = md.variable("y", "input", None, "inputs.y").unwrap_err().to_string();
        assert!(e.contains("causality \"output\""), "{e}");
        let e = md.variable("k", "parameter", Some(VarType::Real), "p").unwrap_err().to_string();
        assert!(e.contains("is Boolean, not Real"), "{e}");
        let e = ModelDescription::parse(&XML.replace("2.0", "1.0")).unwrap_err().to_string();
        assert!(e.contains("FMI 2.0 and 3.0"), "{e}");
        let e = ModelDescription::parse(&XML.replace("CoSimulation", "ModelExchange")).unwrap_err().to_string();
        assert!(e.contains("co-simulation"), "{e}");
    }

    const XML3: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="{3}">
  <CoSimulation modelIdentifier="m3" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="u" valueReference="1" causality="input" start="0" unit="m"/>
    <Float64 name="y" valueReference="2" causality="output"/>
    <Boolean name="k" valueReference="3" causality="parameter" variability="fixed" start="true"/>
    <Int32 name="n" valueReference="4" causality="parameter" variability="fixed" start="1"/>
    <UInt16 name="w" valueReference="5" causality="parameter" variability="fixed" start="1"/>
    <Float64 name="a" valueReference="6" causality="input" start="0 0"><Dimension start="2"/></Float64>
  </ModelVariables>
  <ModelStructure><Output valueReference="2"/></ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn fmi3_variables_are_read_with_their_fmi3_types() {
        let md = ModelDescription::parse(XML3).unwrap();
        assert_eq!(md.version, FmiVersion::V3);
        assert_eq!((md.instantiation_token.as_str(), md.model_identifier.as_str()), ("{3}", "m3"));
        let u = md.variable("u", "input", Some(VarType::Real), "k").unwrap();
        assert_eq!((u.value_reference, u.unit.as_deref(), u.variability.as_str()), (1, Some("m"), "continuous"));
        assert_eq!(md.variable("n", "parameter", Some(VarType::Integer), "p").unwrap().variability, "fixed");
        let e = md.variable("k", "parameter", Some(VarType::Real), "p").unwrap_err().to_string();
        assert!(e.contains("is Boolean, not Float64"), "{e}");
        let e = md.variable("w", "parameter", Some(VarType::Integer), "p").unwrap_err().to_string();
        assert!(e.contains("is UInt16, not Int32"), "{e}");
        let e = md.variable("a", "input", Some(VarType::Real), "inputs.a").unwrap_err().to_string();
        assert!(e.contains("is an array"), "{e}");
        let e = md.variable("v", "output", Some(VarType::Real), "outputs.v").unwrap_err().to_string();
        assert!(e.contains("its outputs: y"), "{e}");
        let e = ModelDescription::parse(&XML3.replace("instantiationToken", "guid")).unwrap_err().to_string();
        assert!(e.contains("no instantiationToken"), "{e}");
        let e = ModelDescription::parse(&XML3.replace("CoSimulation", "ModelExchange")).unwrap_err().to_string();
        assert!(e.contains("model-exchange-only"), "{e}");
    }
}
