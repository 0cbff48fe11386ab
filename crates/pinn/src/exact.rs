//! f64 values as decimal strings in JSON: Rust prints the shortest string that parses back
//! to the same bits and parses correctly rounded, while serde_json's default float parser
//! is not correctly rounded. A checkpoint must reload its Fourier matrix to the bit.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

fn parse<E: serde::de::Error>(s: &str) -> Result<f64, E> {
    s.parse::<f64>().map_err(|e| E::custom(format!("`{s}` is not a number: {e}")))
}

/// One f64.
pub mod scalar {
    use super::*;

    /// Serialises as a string.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        v.to_string().serialize(s)
    }

    /// Parses the string.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        parse(&String::deserialize(d)?)
    }
}

/// A pair of f64.
pub mod pair {
    use super::*;

    /// Serialises as two strings.
    pub fn serialize<S: Serializer>(v: &[f64; 2], s: S) -> Result<S::Ok, S::Error> {
        [v[0].to_string(), v[1].to_string()].serialize(s)
    }

    /// Parses two strings.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
        let [a, b] = <[String; 2]>::deserialize(d)?;
        Ok([parse(&a)?, parse(&b)?])
    }
}

/// Rows of f64.
pub mod rows {
    use super::*;

    /// Serialises as rows of strings.
    pub fn serialize<S: Serializer>(v: &[Vec<f64>], s: S) -> Result<S::Ok, S::Error> {
        let text: Vec<Vec<String>> = v.iter().map(|r| r.iter().map(f64::to_string).collect()).collect();
        text.serialize(s)
    }

    /// Parses rows of strings.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vec<f64>>, D::Error> {
        let text = Vec::<Vec<String>>::deserialize(d)?;
        text.iter().map(|r| r.iter().map(|x| parse(x)).collect()).collect()
    }
}
