//! The entity arena: every data record decoded (in parallel) into compact [`Value`]s, indexed by
//! instance number, with borrowed read access for the mapping stage.

use crate::error::{Location, ParseError};
use crate::lexer::{LineIndex, Span};
use crate::string::decode_string;
use crate::value::{parse_header_record, parse_record, Value};
use nurbs::EntityId;
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::OnceLock;

/// Records decoded per parallel task.
const CHUNK_RECORDS: usize = 16 * 1024;
/// Marks an absent slot in the dense index.
const NO_SLOT: u32 = u32::MAX;

#[derive(Clone, Copy, Debug)]
struct Record {
    offset: u32,
    end: u32,
    chunk: u32,
    start: u32,
}

#[derive(Debug)]
enum IdIndex {
    Dense(Vec<u32>),
    Sparse(HashMap<u64, u32>),
}

/// All data records of a file, decoded.
#[derive(Debug)]
pub struct Arena<'a> {
    bytes: &'a [u8],
    chunks: Vec<Vec<Value>>,
    records: Vec<Record>,
    index: IdIndex,
    lines: OnceLock<LineIndex>,
    skipped: Vec<SkippedRecord>,
    types: TypeIndex,
}

/// FNV-1a: type names are short, so this beats SipHash for the type index.
#[derive(Default, Clone, Copy)]
struct Fnv(u64);

impl std::hash::Hasher for Fnv {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        let mut h = if self.0 == 0 { 0xcbf2_9ce4_8422_2325 } else { self.0 };
        for &b in bytes {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
        self.0 = h;
    }
}

type FnvMap<K, V> = HashMap<K, V, std::hash::BuildHasherDefault<Fnv>>;

/// Slots of every simple record by (upper-case) type name, and of every complex record, also by
/// each of its part names.
#[derive(Debug, Default)]
struct TypeIndex {
    simple: FnvMap<Box<[u8]>, Vec<Slot>>,
    complex: Vec<Slot>,
    complex_parts: FnvMap<Box<[u8]>, Vec<Slot>>,
}

impl TypeIndex {
    fn build(chunks: &[Vec<Value>], records: &[Record], bytes: &[u8]) -> TypeIndex {
        let mut t = TypeIndex::default();
        let mut lists: Vec<Vec<Slot>> = Vec::new();
        // Raw spelling → list (no allocation per record); upper-case name → list, to merge
        // spellings that differ only in case.
        let mut by_raw: FnvMap<&[u8], usize> = FnvMap::default();
        let mut by_upper: FnvMap<Box<[u8]>, usize> = FnvMap::default();
        // Consecutive records often share a type: the last name saves a hash lookup.
        let mut last: (&[u8], usize) = (&[], usize::MAX);
        for (slot, r) in records.iter().enumerate() {
            let vals = &chunks[r.chunk as usize];
            match vals[r.start as usize] {
                Value::Typed { name, .. } => {
                    let raw = name.of(bytes);
                    if last.1 == usize::MAX || last.0 != raw {
                        let id = match by_raw.get(raw) {
                            Some(&id) => id,
                            None => {
                                let upper = raw.to_ascii_uppercase().into_boxed_slice();
                                let id = *by_upper.entry(upper).or_insert_with(|| {
                                    lists.push(Vec::new());
                                    lists.len() - 1
                                });
                                by_raw.insert(raw, id);
                                id
                            }
                        };
                        last = (raw, id);
                    }
                    lists[last.1].push(slot as Slot);
                }
                Value::List { len, .. } => {
                    t.complex.push(slot as Slot);
                    for i in (Siblings { vals, next: r.start as usize + 1, left: len as usize }) {
                        if let Value::Typed { name, .. } = vals[i] {
                            let key = name.of(bytes).to_ascii_uppercase().into_boxed_slice();
                            t.complex_parts.entry(key).or_default().push(slot as Slot);
                        }
                    }
                }
                _ => {}
            }
        }
        let mut lists: Vec<Option<Vec<Slot>>> = lists.into_iter().map(Some).collect();
        t.simple = by_upper.into_iter().map(|(k, id)| (k, lists[id].take().unwrap_or_default())).collect();
        t
    }
}

fn slots_in<'m>(m: &'m FnvMap<Box<[u8]>, Vec<Slot>>, key: &str) -> &'m [Slot] {
    m.get(key.as_bytes()).map_or(&[], |v| v.as_slice())
}

/// A data record that could not be decoded and was left out.
#[derive(Clone, Debug, PartialEq)]
pub struct SkippedRecord {
    /// Its instance number, when the `#n` prefix was readable.
    pub entity: Option<EntityId>,
    /// Where decoding failed.
    pub location: Location,
    /// Why.
    pub message: String,
}

type ChunkOut = (Vec<Record>, Vec<u64>, Vec<Value>, Vec<(usize, &'static str, Option<u64>)>);

/// Decodes the data records. `parallel` chooses rayon over the current thread only. With
/// `strict`, the first malformed record is an error; otherwise it is skipped and listed in
/// [`Arena::skipped`].
pub fn build_arena<'a>(bytes: &'a [u8], spans: &[Span], parallel: bool, strict: bool) -> Result<Arena<'a>, ParseError> {
    let decode = |(ci, chunk): (usize, &[Span])| -> ChunkOut {
        // About one value per 6 bytes of record text in real files.
        let text: usize = chunk.iter().map(|s| (s.end - s.start) as usize).sum();
        let mut values = Vec::with_capacity(text / 6 + chunk.len());
        let mut recs = Vec::with_capacity(chunk.len());
        let mut ids = Vec::with_capacity(chunk.len());
        let mut errs = Vec::new();
        for s in chunk {
            let start = values.len() as u32;
            match parse_record(bytes, *s, &mut values) {
                Ok(id) => {
                    recs.push(Record { offset: s.start, end: s.end, chunk: ci as u32, start });
                    ids.push(id);
                }
                Err((at, m)) => {
                    values.truncate(start as usize);
                    errs.push((at, m, leading_id(bytes, *s)));
                }
            }
        }
        (recs, ids, values, errs)
    };
    let decoded: Vec<ChunkOut> = if parallel {
        spans.par_chunks(CHUNK_RECORDS).enumerate().map(decode).collect()
    } else {
        spans.chunks(CHUNK_RECORDS).enumerate().map(decode).collect()
    };
    let mut chunks = Vec::with_capacity(decoded.len());
    let mut records = Vec::with_capacity(spans.len());
    let mut failed = Vec::new();
    // Instance numbers are needed only to build the index; `Entity::id` reads them from the text.
    let mut ids = Vec::with_capacity(spans.len());
    for (r, i, v, e) in decoded {
        records.extend(r);
        ids.extend(i);
        chunks.push(v);
        failed.extend(e);
    }
    let lines = OnceLock::new();
    let mut skipped = Vec::with_capacity(failed.len());
    if !failed.is_empty() {
        let li: &LineIndex = lines.get_or_init(|| LineIndex::new(bytes));
        for (at, message, id) in failed {
            let location = li.location(at as u32);
            if strict {
                return Err(ParseError::Syntax { location, entity: id.map(EntityId), message: message.to_string() });
            }
            skipped.push(SkippedRecord { entity: id.map(EntityId), location, message: message.to_string() });
        }
    }
    let index = build_index(bytes, &records, &ids)?;
    drop(ids);
    let types = TypeIndex::build(&chunks, &records, bytes);
    Ok(Arena { bytes, chunks, records, index, lines, skipped, types })
}

/// Decodes header records into an arena of their own (instance numbers 1, 2, …).
pub fn build_arena_from_header<'a>(bytes: &'a [u8], spans: &[Span]) -> Result<Arena<'a>, ParseError> {
    let mut values = Vec::new();
    let mut records = Vec::with_capacity(spans.len());
    for s in spans {
        let start = values.len() as u32;
        parse_header_record(bytes, *s, &mut values).map_err(|(at, m)| ParseError::Syntax {
            location: LineIndex::new(bytes).location(at as u32),
            entity: None,
            message: format!("in the header: {m}"),
        })?;
        records.push(Record { offset: s.start, end: s.end, chunk: 0, start });
    }
    let ids: Vec<u64> = (1..=records.len() as u64).collect();
    let index = build_index(bytes, &records, &ids)?;
    let chunks = vec![values];
    let types = TypeIndex::build(&chunks, &records, bytes);
    Ok(Arena { bytes, chunks, records, index, lines: OnceLock::new(), skipped: Vec::new(), types })
}

/// The `#n` at the start of a span, if it parses, for error messages.
fn leading_id(bytes: &[u8], s: Span) -> Option<u64> {
    let b = s.of(bytes);
    let digits = b.strip_prefix(b"#")?;
    let n = digits.iter().take_while(|c| c.is_ascii_digit()).count();
    std::str::from_utf8(&digits[..n]).ok()?.parse().ok()
}

fn build_index(bytes: &[u8], records: &[Record], ids: &[u64]) -> Result<IdIndex, ParseError> {
    let max = ids.iter().copied().max().unwrap_or(0);
    let dup = |slot: usize, first: usize| {
        let li = LineIndex::new(bytes);
        ParseError::DuplicateEntity {
            entity: EntityId(ids[slot]),
            location: li.location(records[slot].offset),
            first: li.location(records[first].offset),
        }
    };
    if max <= 4 * records.len() as u64 + 1024 {
        let mut dense = vec![NO_SLOT; max as usize + 1];
        for (slot, &id) in ids.iter().enumerate() {
            let e = &mut dense[id as usize];
            if *e != NO_SLOT {
                return Err(dup(slot, *e as usize));
            }
            *e = slot as u32;
        }
        Ok(IdIndex::Dense(dense))
    } else {
        let mut map = HashMap::with_capacity(records.len());
        for (slot, &id) in ids.iter().enumerate() {
            if let Some(first) = map.insert(id, slot as u32) {
                return Err(dup(slot, first as usize));
            }
        }
        Ok(IdIndex::Sparse(map))
    }
}

/// A record slot: the position of a record in file order.
pub type Slot = u32;

impl<'a> Arena<'a> {
    /// Malformed records that were left out (lenient mode).
    pub fn skipped(&self) -> &[SkippedRecord] {
        &self.skipped
    }
    /// Entities that are of type `name` (case-insensitive): simple instances of it and complex
    /// instances with such a part, in file order.
    pub fn of_type(&self, name: &str) -> Vec<Entity<'_, 'a>> {
        let key = name.to_ascii_uppercase();
        let (simple, complex) = (slots_in(&self.types.simple, &key), slots_in(&self.types.complex_parts, &key));
        let mut slots: Vec<Slot> = simple.iter().chain(complex).copied().collect();
        if !simple.is_empty() && !complex.is_empty() {
            slots.sort_unstable();
        }
        slots.into_iter().map(|s| self.at(s)).collect()
    }
    /// The distinct simple type names (upper case) with their record counts.
    pub fn simple_type_counts(&self) -> impl Iterator<Item = (&str, usize)> + '_ {
        self.types.simple.iter().map(|(k, v)| (std::str::from_utf8(k).unwrap_or(""), v.len()))
    }
    /// Slots of the simple records of an (upper-case) type.
    pub fn slots_of_simple_type(&self, name: &str) -> &[Slot] {
        self.types.simple.get(name.as_bytes()).map_or(&[], |v| v.as_slice())
    }
    /// Every complex instance, in file order.
    pub fn complex(&self) -> impl Iterator<Item = Entity<'_, 'a>> + '_ {
        self.types.complex.iter().map(move |&s| self.at(s))
    }
    /// Number of records.
    pub fn len(&self) -> usize {
        self.records.len()
    }
    /// True when there are no records.
    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }
    /// Total decoded values (for memory accounting).
    pub fn num_values(&self) -> usize {
        self.chunks.iter().map(Vec::len).sum()
    }
    /// The slot of instance `#id`.
    pub fn slot(&self, id: u64) -> Option<Slot> {
        match &self.index {
            IdIndex::Dense(d) => d.get(id as usize).copied().filter(|&s| s != NO_SLOT),
            IdIndex::Sparse(m) => m.get(&id).copied(),
        }
    }
    /// The entity at a slot.
    pub fn at(&self, slot: Slot) -> Entity<'_, 'a> {
        Entity { arena: self, slot }
    }
    /// The entity `#id`.
    pub fn get(&self, id: u64) -> Option<Entity<'_, 'a>> {
        self.slot(id).map(|s| self.at(s))
    }
    /// Every entity in file order.
    pub fn iter(&self) -> impl Iterator<Item = Entity<'_, 'a>> + '_ {
        (0..self.records.len() as u32).map(move |s| self.at(s))
    }
    /// The line of a record.
    pub fn line_of(&self, slot: Slot) -> u32 {
        self.location_of(self.records[slot as usize].offset).line
    }
    /// Location of a byte offset.
    pub fn location_of(&self, offset: u32) -> Location {
        self.lines.get_or_init(|| LineIndex::new(self.bytes)).location(offset)
    }
    /// The text of a record, without its `;`.
    pub fn text_of(&self, slot: Slot) -> &'a [u8] {
        let r = &self.records[slot as usize];
        &self.bytes[r.offset as usize..r.end as usize]
    }
    /// The file's bytes.
    pub fn bytes(&self) -> &'a [u8] {
        self.bytes
    }
}

/// A borrowed view of one entity record.
#[derive(Clone, Copy)]
pub struct Entity<'r, 'a> {
    arena: &'r Arena<'a>,
    slot: Slot,
}

impl<'r, 'a> Entity<'r, 'a> {
    fn rec(&self) -> &'r Record {
        &self.arena.records[self.slot as usize]
    }
    fn vals(&self) -> &'r [Value] {
        &self.arena.chunks[self.rec().chunk as usize]
    }
    /// The record's slot.
    pub fn slot(&self) -> Slot {
        self.slot
    }
    /// The instance name.
    pub fn id(&self) -> EntityId {
        let r = self.rec();
        EntityId(leading_id(self.arena.bytes, Span { start: r.offset, end: r.end }).unwrap_or(0))
    }
    /// The record's line.
    pub fn line(&self) -> u32 {
        self.arena.line_of(self.slot)
    }
    /// True for a complex instance `(A() B())`.
    pub fn is_complex(&self) -> bool {
        matches!(self.vals()[self.rec().start as usize], Value::List { .. })
    }
    /// The type name of a simple instance, or the empty string for a complex one.
    pub fn type_name(&self) -> &'a str {
        match self.vals()[self.rec().start as usize] {
            Value::Typed { name, .. } => ascii(name.of(self.arena.bytes)),
            _ => "",
        }
    }
    /// True when the simple type name is `name`, or a complex instance has a part `name`
    /// (case-insensitive).
    pub fn is(&self, name: &str) -> bool {
        match self.vals()[self.rec().start as usize] {
            Value::Typed { name: n, .. } => n.of(self.arena.bytes).eq_ignore_ascii_case(name.as_bytes()),
            _ => self.part_index(name).is_some(),
        }
    }
    /// Index of the `Typed` value of part `name` (simple instances: the record itself).
    fn part_index(&self, name: &str) -> Option<usize> {
        let vals = self.vals();
        let start = self.rec().start as usize;
        let (first, count) = match vals[start] {
            Value::List { len, .. } => (start + 1, len as usize),
            _ => (start, 1),
        };
        let bytes = self.arena.bytes;
        Siblings { vals, next: first, left: count }.find(|&i| match vals[i] {
            Value::Typed { name: n, .. } => n.of(bytes).eq_ignore_ascii_case(name.as_bytes()),
            _ => false,
        })
    }
    /// The parts of the instance: one for a simple instance, several for a complex one.
    pub fn parts(&self) -> impl Iterator<Item = (&'a str, Args<'r, 'a>)> + 'r {
        let vals = self.vals();
        let arena = self.arena;
        let start = self.rec().start as usize;
        let (first, count) = match vals[start] {
            Value::List { len, .. } => (start + 1, len as usize),
            _ => (start, 1),
        };
        Siblings { vals, next: first, left: count }.filter_map(move |i| match vals[i] {
            Value::Typed { name, .. } => Some((ascii(name.of(arena.bytes)), Args { arena, vals, list: i })),
            _ => None,
        })
    }
    /// The arguments of the part named `name` of a complex instance (or of a simple instance of
    /// that type).
    pub fn part(&self, name: &str) -> Option<Args<'r, 'a>> {
        self.part_index(name).map(|i| Args { arena: self.arena, vals: self.vals(), list: i })
    }
    /// The arguments of a simple instance (the first part of a complex one).
    pub fn args(&self) -> Args<'r, 'a> {
        let vals = self.vals();
        let start = self.rec().start as usize;
        let typed = match vals[start] {
            Value::List { .. } => start + 1,
            _ => start,
        };
        Args { arena: self.arena, vals, list: typed }
    }
    /// The arena.
    pub fn arena(&self) -> &'r Arena<'a> {
        self.arena
    }
}

fn ascii(b: &[u8]) -> &str {
    // Names are checked to be [A-Za-z0-9_-] by the value parser.
    std::str::from_utf8(b).unwrap_or("")
}

struct Siblings<'r> {
    vals: &'r [Value],
    next: usize,
    left: usize,
}

impl Iterator for Siblings<'_> {
    type Item = usize;
    fn next(&mut self) -> Option<usize> {
        if self.left == 0 {
            return None;
        }
        let i = self.next;
        self.left -= 1;
        self.next = match self.vals[i] {
            Value::List { end, .. } | Value::Typed { end, .. } => end as usize,
            _ => i + 1,
        };
        Some(i)
    }
}

/// A list of parameters (an entity's arguments or a list parameter).
#[derive(Clone, Copy)]
pub struct Args<'r, 'a> {
    arena: &'r Arena<'a>,
    vals: &'r [Value],
    /// Index of the `List` or `Typed` value whose children are the parameters.
    list: usize,
}

impl<'r, 'a> Args<'r, 'a> {
    /// Number of parameters.
    pub fn len(&self) -> usize {
        match self.vals[self.list] {
            Value::List { len, .. } => len as usize,
            Value::Typed { len, .. } => len as usize,
            _ => 0,
        }
    }
    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The parameters in order.
    pub fn iter(&self) -> impl Iterator<Item = Param<'r, 'a>> + 'r {
        let (arena, vals) = (self.arena, self.vals);
        Siblings { vals, next: self.list + 1, left: self.len() }.map(move |i| Param { arena, vals, i })
    }
    /// Parameter `k`, if present.
    pub fn get(&self, k: usize) -> Option<Param<'r, 'a>> {
        self.iter().nth(k)
    }
}

/// One parameter.
#[derive(Clone, Copy)]
pub struct Param<'r, 'a> {
    arena: &'r Arena<'a>,
    vals: &'r [Value],
    i: usize,
}

impl<'r, 'a> Param<'r, 'a> {
    /// The raw value, with a typed parameter `NAME(x)` unwrapped to `x`.
    pub fn value(&self) -> Value {
        let p = self.untyped();
        p.vals[p.i]
    }
    fn untyped(&self) -> Param<'r, 'a> {
        let mut p = *self;
        for _ in 0..8 {
            match p.vals[p.i] {
                // Typed(name) is followed by its parameters; take the first.
                Value::Typed { len, .. } if len >= 1 => p.i += 1,
                _ => return p,
            }
        }
        p
    }
    /// The type name of a typed parameter `NAME(x)`.
    pub fn type_name(&self) -> Option<&'a str> {
        match self.vals[self.i] {
            Value::Typed { name, .. } => Some(ascii(name.of(self.arena.bytes))),
            _ => None,
        }
    }
    /// A real (integers are accepted too).
    pub fn real(&self) -> Option<f64> {
        match self.value() {
            Value::Real(r) => Some(r),
            Value::Int(i) => Some(i as f64),
            _ => None,
        }
    }
    /// An integer.
    pub fn int(&self) -> Option<i64> {
        match self.value() {
            Value::Int(i) => Some(i),
            Value::Real(r) if r.fract() == 0.0 && r.abs() < 9.0e15 => Some(r as i64),
            _ => None,
        }
    }
    /// A reference `#n`.
    pub fn reference(&self) -> Option<u64> {
        match self.value() {
            Value::Ref(r) => Some(r),
            _ => None,
        }
    }
    /// The referenced entity, if the reference resolves.
    pub fn entity(&self) -> Option<Entity<'r, 'a>> {
        self.reference().and_then(|r| self.arena.get(r))
    }
    /// A string, decoded (escapes and code pages; non-UTF-8 bytes leniently).
    pub fn string(&self) -> Option<String> {
        match self.value() {
            Value::Str(s) => Some(decode_string(s.of(self.arena.bytes))),
            _ => None,
        }
    }
    /// An enumeration name without dots.
    pub fn enumeration(&self) -> Option<&'a str> {
        match self.value() {
            Value::Enum(s) => Some(ascii(s.of(self.arena.bytes))),
            _ => None,
        }
    }
    /// A logical: `.T.` → `Some(true)`, `.F.` → `Some(false)`, `.U.` or anything else → `None`.
    pub fn logical(&self) -> Option<bool> {
        match self.enumeration() {
            Some(e) if e.eq_ignore_ascii_case("T") || e.eq_ignore_ascii_case("TRUE") => Some(true),
            Some(e) if e.eq_ignore_ascii_case("F") || e.eq_ignore_ascii_case("FALSE") => Some(false),
            _ => None,
        }
    }
    /// A list.
    pub fn list(&self) -> Option<Args<'r, 'a>> {
        let p = self.untyped();
        match p.vals[p.i] {
            Value::List { .. } => Some(Args { arena: p.arena, vals: p.vals, list: p.i }),
            _ => None,
        }
    }
    /// True for `$`.
    pub fn is_null(&self) -> bool {
        matches!(self.value(), Value::Null)
    }
}
