//! ROS 2 type hashes (REP 2011, "RIHS01"), as rosbag2 stores them in the `topic_type_hash`
//! channel metadata and `type_description_hash` of its bag metadata.
//!
//! The algorithm is rosidl_generator_type_description's `calculate_type_hash`: the type's
//! `type_description_interfaces/TypeDescription` (its own field list plus every type it refers
//! to, directly or not, sorted by name), with default values left out, written as JSON the way
//! Python's `json.dumps(separators=(', ', ': '))` writes it (keys in declaration order, no
//! indentation, ASCII only), hashed with SHA-256 and written `RIHS01_<64 hex digits>`.
//! Field type ids are those of `type_description_interfaces/msg/FieldType`; a `.msg` type maps
//! to its IDL type the way rosidl_adapter converts it (`char` → uint8, `byte` → octet, …).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use fracsim_msgs::RosMessage;
use sha2::{Digest, Sha256};

/// Prefix of a version-1 ROS interface hash.
pub const RIHS01_PREFIX: &str = "RIHS01_";
/// `FieldType.FIELD_TYPE_NESTED_TYPE`: a field whose type is another message.
pub const FIELD_TYPE_NESTED_TYPE: u8 = 1;
/// `FieldType.FIELD_TYPE_BOUNDED_STRING`.
pub const FIELD_TYPE_BOUNDED_STRING: u8 = 21;
/// `FieldType.FIELD_TYPE_BOUNDED_WSTRING`.
pub const FIELD_TYPE_BOUNDED_WSTRING: u8 = 22;
/// Added to a value type's id for a fixed-size array `T[N]`.
pub const FIELD_TYPE_ARRAY_OFFSET: u8 = 48;
/// Added to a value type's id for a bounded sequence `T[<=N]`.
pub const FIELD_TYPE_BOUNDED_SEQUENCE_OFFSET: u8 = 96;
/// Added to a value type's id for an unbounded sequence `T[]`.
pub const FIELD_TYPE_UNBOUNDED_SEQUENCE_OFFSET: u8 = 144;
/// The field rosidl gives a message without fields (IDL structures need one member).
pub const EMPTY_MESSAGE_FIELD: &str = "structure_needs_at_least_one_member";

/// Why a definition could not be hashed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TypeHashError {
    /// A type name is not of the form `pkg/msg/Name`.
    #[error("type name {type_name:?} is not of the form pkg/msg/Name")]
    BadTypeName {
        /// The name.
        type_name: String,
    },
    /// A definition line is neither a field, a constant, a comment nor blank.
    #[error("{type_name}: cannot parse line {line:?}: {reason}")]
    BadLine {
        /// The type being parsed.
        type_name: String,
        /// The line (comment removed).
        line: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A field refers to a type whose definition was not supplied.
    #[error("{type_name} refers to {missing}, whose definition was not given")]
    MissingDefinition {
        /// The referring type.
        type_name: String,
        /// The type without a definition.
        missing: String,
    },
}

/// `type_description_interfaces/FieldType` of one field.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldType {
    /// `FIELD_TYPE_*` id (value type id plus the array / sequence offset).
    pub type_id: u8,
    /// Array size or sequence bound (0 otherwise).
    pub capacity: u64,
    /// Bound of a bounded string (0 otherwise).
    pub string_capacity: u64,
    /// `pkg/msg/Name` of a nested type (empty otherwise).
    pub nested_type_name: String,
}

/// `type_description_interfaces/Field` without its default value (which the hash leaves out).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    /// Field name.
    pub name: String,
    /// Field type.
    pub field_type: FieldType,
}

/// `type_description_interfaces/IndividualTypeDescription`: one type's own fields.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IndividualTypeDescription {
    /// `pkg/msg/Name`.
    pub type_name: String,
    /// Fields in declaration order (constants are not fields).
    pub fields: Vec<Field>,
}

fn value_type_id(base: &str) -> Option<u8> {
    Some(match base {
        "int8" => 2,
        "uint8" | "char" => 3,
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" => 10,
        "float64" => 11,
        "bool" => 15,
        "byte" => 16,
        "string" => 17,
        "wstring" => 18,
        _ => return None,
    })
}

/// The package of a `pkg/msg/Name` type name.
fn package_of(type_name: &str) -> Result<&str, TypeHashError> {
    let parts: Vec<&str> = type_name.split('/').collect();
    match parts.as_slice() {
        [pkg, "msg", name] if !pkg.is_empty() && !name.is_empty() => Ok(pkg),
        _ => Err(TypeHashError::BadTypeName { type_name: type_name.to_string() }),
    }
}

/// Parses the `.msg` field type `token` of a field of a type in package `pkg`.
fn parse_field_type(token: &str, pkg: &str) -> Result<FieldType, String> {
    let (base, offset, capacity) = match token.split_once('[') {
        None => (token, 0, 0),
        Some((base, rest)) => {
            let inner = rest.strip_suffix(']').ok_or("unclosed '['")?;
            if inner.is_empty() {
                (base, FIELD_TYPE_UNBOUNDED_SEQUENCE_OFFSET, 0)
            } else if let Some(bound) = inner.strip_prefix("<=") {
                let n = bound.parse::<u64>().map_err(|_| format!("bad sequence bound {bound:?}"))?;
                (base, FIELD_TYPE_BOUNDED_SEQUENCE_OFFSET, n)
            } else {
                let n = inner.parse::<u64>().map_err(|_| format!("bad array size {inner:?}"))?;
                (base, FIELD_TYPE_ARRAY_OFFSET, n)
            }
        }
    };
    let mut string_capacity = 0;
    let mut nested_type_name = String::new();
    let value_id = if let Some((kind, bound)) = base.split_once("<=") {
        string_capacity = bound.parse::<u64>().map_err(|_| format!("bad string bound {bound:?}"))?;
        match kind {
            "string" => FIELD_TYPE_BOUNDED_STRING,
            "wstring" => FIELD_TYPE_BOUNDED_WSTRING,
            other => return Err(format!("only strings take a bound, not {other:?}")),
        }
    } else if let Some(id) = value_type_id(base) {
        id
    } else {
        let parts: Vec<&str> = base.split('/').collect();
        nested_type_name = match parts.as_slice() {
            [name] => format!("{pkg}/msg/{name}"),
            [p, name] => format!("{p}/msg/{name}"),
            [p, "msg", name] => format!("{p}/msg/{name}"),
            _ => return Err(format!("bad type {base:?}")),
        };
        if !nested_type_name.split('/').all(|s| !s.is_empty() && s.bytes().all(is_name_byte)) {
            return Err(format!("bad type {base:?}"));
        }
        FIELD_TYPE_NESTED_TYPE
    };
    Ok(FieldType { type_id: value_id + offset, capacity, string_capacity, nested_type_name })
}

fn is_name_byte(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

/// The fields of the `.msg` `definition` of `type_name` (`pkg/msg/Name`): comments, blank lines
/// and constants (`TYPE NAME=value`) skipped; default values ignored.
pub fn parse_msg(type_name: &str, definition: &str) -> Result<IndividualTypeDescription, TypeHashError> {
    let pkg = package_of(type_name)?;
    let mut fields = Vec::new();
    for raw in definition.lines() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let bad = |reason: String| TypeHashError::BadLine {
            type_name: type_name.to_string(),
            line: line.to_string(),
            reason,
        };
        let mut tokens = line.split_whitespace();
        let (Some(type_token), Some(rest)) = (tokens.next(), tokens.next()) else {
            return Err(bad("expected `type name`".into()));
        };
        // The '=' of a constant; a bounded string's "<=" belongs to the type token.
        if line[type_token.len()..].contains('=') {
            continue;
        }
        if !rest.bytes().all(is_name_byte) || rest.starts_with(|c: char| c.is_ascii_digit()) {
            return Err(bad(format!("bad field name {rest:?}")));
        }
        let field_type = parse_field_type(type_token, pkg).map_err(bad)?;
        fields.push(Field { name: rest.to_string(), field_type });
    }
    if fields.is_empty() {
        let field_type =
            FieldType { type_id: 3, capacity: 0, string_capacity: 0, nested_type_name: String::new() };
        fields.push(Field { name: EMPTY_MESSAGE_FIELD.to_string(), field_type });
    }
    Ok(IndividualTypeDescription { type_name: type_name.to_string(), fields })
}

/// `s` as a JSON string the way Python's `json.dumps(ensure_ascii=True)` writes it.
fn push_json_string(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if c.is_ascii() && !c.is_ascii_control() => out.push(c),
            c => {
                let mut units = [0u16; 2];
                for unit in c.encode_utf16(&mut units) {
                    let _ = write!(out, "\\u{unit:04x}");
                }
            }
        }
    }
    out.push('"');
}

fn push_individual(out: &mut String, description: &IndividualTypeDescription) {
    out.push_str("{\"type_name\": ");
    push_json_string(out, &description.type_name);
    out.push_str(", \"fields\": [");
    for (i, field) in description.fields.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        out.push_str("{\"name\": ");
        push_json_string(out, &field.name);
        let t = &field.field_type;
        let _ = write!(
            out,
            ", \"type\": {{\"type_id\": {}, \"capacity\": {}, \"string_capacity\": {}, \"nested_type_name\": ",
            t.type_id, t.capacity, t.string_capacity
        );
        push_json_string(out, &t.nested_type_name);
        out.push_str("}}");
    }
    out.push_str("]}");
}

/// The canonical JSON of a full `TypeDescription` (the text that is hashed): `top` and the
/// `referenced` descriptions, which are written sorted by type name.
pub fn type_description_json(
    top: &IndividualTypeDescription,
    referenced: &[IndividualTypeDescription],
) -> String {
    let mut sorted: Vec<&IndividualTypeDescription> = referenced.iter().collect();
    sorted.sort_by(|a, b| a.type_name.cmp(&b.type_name));
    let mut out = String::from("{\"type_description\": ");
    push_individual(&mut out, top);
    out.push_str(", \"referenced_type_descriptions\": [");
    for (i, description) in sorted.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        push_individual(&mut out, description);
    }
    out.push_str("]}");
    out
}

/// `RIHS01_` + the SHA-256 of `json` in lower-case hex.
pub fn rihs01(json: &str) -> String {
    let digest = Sha256::digest(json.as_bytes());
    let mut out = String::with_capacity(RIHS01_PREFIX.len() + 64);
    out.push_str(RIHS01_PREFIX);
    for byte in digest {
        let _ = write!(out, "{byte:02x}");
    }
    out
}

/// The RIHS01 hash of `type_name` with `.msg` text `definition`, given the definitions of the
/// types it refers to (directly or through each other) as `(pkg/msg/Name, .msg text)`.
/// Definitions it does not refer to are ignored; a referenced type without one is an error.
pub fn type_hash(
    type_name: &str,
    definition: &str,
    dependencies: &[(&str, &str)],
) -> Result<String, TypeHashError> {
    let top = parse_msg(type_name, definition)?;
    let known: BTreeMap<&str, &str> = dependencies.iter().copied().collect();
    let mut referenced: BTreeMap<String, IndividualTypeDescription> = BTreeMap::new();
    let mut pending: Vec<(String, String)> = Vec::new();
    let nested = |d: &IndividualTypeDescription| -> Vec<(String, String)> {
        let names: BTreeSet<&str> = d
            .fields
            .iter()
            .map(|f| f.field_type.nested_type_name.as_str())
            .filter(|n| !n.is_empty())
            .collect();
        names.into_iter().map(|n| (d.type_name.clone(), n.to_string())).collect()
    };
    pending.extend(nested(&top));
    while let Some((referrer, name)) = pending.pop() {
        if referenced.contains_key(&name) || name == type_name {
            continue;
        }
        let Some(text) = known.get(name.as_str()) else {
            return Err(TypeHashError::MissingDefinition { type_name: referrer, missing: name });
        };
        let description = parse_msg(&name, text)?;
        pending.extend(nested(&description));
        referenced.insert(name, description);
    }
    let referenced: Vec<IndividualTypeDescription> = referenced.into_values().collect();
    Ok(rihs01(&type_description_json(&top, &referenced)))
}

/// The RIHS01 hash of `M` from its `.msg` definition and dependencies.
pub fn type_hash_of<M: RosMessage>() -> Result<String, TypeHashError> {
    type_hash(M::ROS_TYPE, M::MSG_DEFINITION, M::DEPENDENCIES)
}

#[cfg(test)]
#[path = "type_hash_tests.rs"]
mod tests;
