//! Fixed-size arrays that refuse extra and missing elements (`resolution = [480, 320, 3]`,
//! `position = [0, 0]`): serde's own `[T; N]` stops reading after N and the TOML reader does not
//! complain about the rest. Every fixed-size array key of the scene format goes through here:
//! `exact_array::KEY::deserialize` for `[T; N]`, `::option` for `Option<[T; N]>`, `::vec` for
//! `Vec<[T; N]>`, `::option_vec` for `Option<Vec<[T; N]>>`, and [`pairs`] for the
//! `[frame, value]` pairs of `[[animate]]`. The error ([`message`]) carries the key's name, so
//! `crate::scene::parse_toml` can point at the key even inside a tagged table (where serde
//! loses the path), and shows "expected an array of N elements, got M".

use serde::{Deserialize, Deserializer};

/// The error for an array `key` of `got` elements where `n` are expected.
pub fn message(key: &str, n: usize, got: usize) -> String {
    format!("array `{key}`: expected an array of {n} elements, got {got}")
}

/// A [`message`] taken apart: the key's name, the elements given and the text to show.
pub fn parse_message(m: &str) -> Option<(&str, usize, &str)> {
    let rest = m.strip_prefix("array `")?;
    let (key, shown) = rest.split_once("`: ")?;
    let got = shown.rsplit("got ").next()?.trim().parse().ok()?;
    Some((key, got, shown))
}

fn exact<T, const N: usize, E: serde::de::Error>(key: &str, v: Vec<T>) -> Result<[T; N], E> {
    let len = v.len();
    v.try_into().map_err(|_| E::custom(message(key, N, len)))
}

pub fn array<'de, D, T, const N: usize>(key: &str, d: D) -> Result<[T; N], D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    exact(key, Vec::deserialize(d)?)
}

pub fn option<'de, D, T, const N: usize>(key: &str, d: D) -> Result<Option<[T; N]>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    Option::<Vec<T>>::deserialize(d)?
        .map(|v| exact(key, v))
        .transpose()
}

pub fn vec<'de, D, T, const N: usize>(key: &str, d: D) -> Result<Vec<[T; N]>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    Vec::<Vec<T>>::deserialize(d)?
        .into_iter()
        .map(|v| exact(key, v))
        .collect()
}

pub fn option_vec<'de, D, T, const N: usize>(
    key: &str,
    d: D,
) -> Result<Option<Vec<[T; N]>>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    Option::<Vec<Vec<T>>>::deserialize(d)?
        .map(|rows| rows.into_iter().map(|v| exact(key, v)).collect())
        .transpose()
}

/// One module per fixed-size array key, holding the four readers for that key's name.
macro_rules! keys {
    ($($key:ident)*) => {$(
        pub mod $key {
            use serde::{Deserialize, Deserializer};

            pub fn deserialize<'de, D, T, const N: usize>(d: D) -> Result<[T; N], D::Error>
            where
                D: Deserializer<'de>,
                T: Deserialize<'de>,
            {
                super::array(stringify!($key), d)
            }

            pub fn option<'de, D, T, const N: usize>(d: D) -> Result<Option<[T; N]>, D::Error>
            where
                D: Deserializer<'de>,
                T: Deserialize<'de>,
            {
                super::option(stringify!($key), d)
            }

            pub fn vec<'de, D, T, const N: usize>(d: D) -> Result<Vec<[T; N]>, D::Error>
            where
                D: Deserializer<'de>,
                T: Deserialize<'de>,
            {
                super::vec(stringify!($key), d)
            }

            pub fn option_vec<'de, D, T, const N: usize>(
                d: D,
            ) -> Result<Option<Vec<[T; N]>>, D::Error>
            where
                D: Deserializer<'de>,
                T: Deserialize<'de>,
            {
                super::option_vec(stringify!($key), d)
            }
        }
    )*};
}

keys!(
    center centre dims direction grids half_size look_at max min normal opacity origin p0 p1
    point points position radii range resolution rotate shutter sigma_a sigma_s spacing
    stretch translate up window
);

/// A `[a, b]` pair of `[[animate]]` `keys`, read as a sequence of exactly two elements.
struct Pair<A, B>(A, B);

impl<'de, A: Deserialize<'de>, B: Deserialize<'de>> Deserialize<'de> for Pair<A, B> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::{Error, IgnoredAny, SeqAccess, Visitor};
        use std::marker::PhantomData;
        struct V<A, B>(PhantomData<(A, B)>);
        impl<'de, A: Deserialize<'de>, B: Deserialize<'de>> Visitor<'de> for V<A, B> {
            type Value = Pair<A, B>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an array [frame, value]")
            }
            fn visit_seq<S: SeqAccess<'de>>(self, mut seq: S) -> Result<Pair<A, B>, S::Error> {
                let short = |got| S::Error::custom(message("keys", 2, got));
                let a = seq.next_element::<A>()?.ok_or_else(|| short(0))?;
                let b = seq.next_element::<B>()?.ok_or_else(|| short(1))?;
                let mut got = 2;
                while seq.next_element::<IgnoredAny>()?.is_some() {
                    got += 1;
                }
                if got != 2 {
                    return Err(S::Error::custom(message("keys", 2, got)));
                }
                Ok(Pair(a, b))
            }
        }
        d.deserialize_seq(V(PhantomData))
    }
}

/// `[[frame, value], ...]`: pairs of exactly two elements.
pub fn pairs<'de, D, A, B>(d: D) -> Result<Vec<(A, B)>, D::Error>
where
    D: Deserializer<'de>,
    A: Deserialize<'de>,
    B: Deserialize<'de>,
{
    Ok(Vec::<Pair<A, B>>::deserialize(d)?
        .into_iter()
        .map(|p| (p.0, p.1))
        .collect())
}
