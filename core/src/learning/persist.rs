//! Saving and loading the whole agent state (memories, labels, configuration) into a
//! caller-provided buffer, as it would go into flash.
//!
//! Layout: a 16-byte header — magic `LNSE`, format version (u16 LE), reserved (u16), body
//! length (u32 LE), CRC-32/IEEE of the body (u32 LE) — then the body: postcard-encoded
//! [`AgentConfig`], the label slots, and per member its representation name, dimension,
//! k-NN settings, eviction policy, instance count and quantisation, its [`Calibration`] and
//! its instances (label, then the record: the features as raw f32 LE, or for a quantised
//! member its scale and codes, [`Quantization::record_len`] bytes).
//!
//! Version 2 added the fusion rule to the configuration, the calibration to each member,
//! and the calibrated unknown mode to the k-NN settings (encoded so that version 1's
//! `Option<f32>` threshold reads unchanged). Version 1 states still load: fusion `Vote`, and
//! each member's calibration rebuilt from its memory where it is used ([`Agent::recalibrate`]).
//! Version 3 added each member's quantisation; versions 1 and 2 load as full precision.
//!
//! Loading checks magic, version, the zero reserved field, length and checksum (distinct
//! errors), then decodes the whole body and checks that it fits the agent before changing
//! anything: a failed load leaves the agent as it was.

use super::{
    agent::{Agent, AgentConfig, Members},
    ensemble::Fusion,
    knn::{KnnParams, MAX_K},
    labels::CategoryId,
    learner::Member,
    memory::EvictionPolicy,
    quantize::Quantization,
    unknown::Calibration,
};
use crate::Error;
use serde::{Deserialize, Serialize};

/// First bytes of every saved state.
pub const MAGIC: [u8; 4] = *b"LNSE";
/// The format version this build writes (it reads this one and versions 1 and 2).
pub const VERSION: u16 = 3;

/// The agent settings as version 1 saved them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
struct AgentConfigV1 {
    self_supervised: bool,
}
/// Header length in bytes.
pub const HEADER_LEN: usize = 16;

/// A member's settings as saved.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MemberHeader<'a> {
    /// Representation name.
    pub name: &'a str,
    /// Feature dimension.
    pub dim: u32,
    /// k-NN settings.
    pub knn: KnnParams,
    /// Eviction policy.
    pub eviction: EvictionPolicy,
    /// Number of stored instances.
    pub instances: u32,
    /// How the instances are stored (full precision before version 3).
    pub quantization: Quantization,
}

/// A member's settings as versions 1 and 2 saved them (no quantisation: full precision).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct MemberHeaderV2<'a> {
    name: &'a str,
    dim: u32,
    knn: KnnParams,
    eviction: EvictionPolicy,
    instances: u32,
}

impl<V: ?Sized, M: Members<V>, const C: usize, const NAME: usize> Agent<V, M, C, NAME> {
    /// Bytes [`Agent::save`] needs (header included).
    pub fn saved_len(&self) -> Result<usize, Error> {
        let mut counter = Writer { buf: None, at: 0 };
        write_body(self, &mut counter)?;
        Ok(HEADER_LEN + counter.at)
    }

    /// Saves the whole state into `buf`, as it would go into flash; returns the bytes
    /// written.
    pub fn save(&self, buf: &mut [u8]) -> Result<usize, Error> {
        save(self, buf)
    }

    /// Replaces the state by the saved one in `bytes` (exactly one saved state, nothing
    /// after it): labels, configuration and every member's memory and settings. The saved
    /// members must match the agent's in number, representation name and dimension, and fit
    /// its capacities; on any error the agent is unchanged.
    pub fn load(&mut self, bytes: &[u8]) -> Result<(), Error> {
        let state = SavedState::parse(bytes)?;
        check_fits(self, &state)?;
        self.labels.clear();
        for slot in state.labels() {
            self.labels.push_slot(slot)?;
        }
        self.config = state.config;
        for (i, saved) in state.members().enumerate() {
            let m = self
                .members
                .get_mut(i)
                .ok_or(Error::Malformed("member count"))?;
            *m.knn_mut() = saved.header.knn;
            m.set_eviction(saved.header.eviction);
            let storage = m.storage_mut();
            storage.truncate(0);
            for (label, raw) in saved.instances() {
                storage.push_le_bytes(label, raw)?;
            }
            *m.calibration_mut() = saved.calibration.unwrap_or_default();
        }
        // A version-1 state saved no calibration: rebuilt here where a member uses it.
        self.recalibrate(false);
        Ok(())
    }
}

fn save<V: ?Sized, M: Members<V>, const C: usize, const NAME: usize>(
    agent: &Agent<V, M, C, NAME>,
    buf: &mut [u8],
) -> Result<usize, Error> {
    let needed = agent.saved_len()?;
    let got = buf.len();
    let (header, body) = buf
        .split_at_mut_checked(HEADER_LEN)
        .filter(|_| got >= needed)
        .ok_or(Error::BufferTooSmall { needed, got })?;
    let mut w = Writer {
        buf: Some(body),
        at: 0,
    };
    write_body(agent, &mut w)?;
    let body_len = w.at;
    let crc = crc32(
        body.get(..body_len)
            .ok_or(Error::BufferTooSmall { needed, got })?,
    );
    let len = u32::try_from(body_len).map_err(|_| Error::BufferTooSmall { needed, got })?;
    header.copy_from_slice(&header_bytes(len, crc));
    Ok(HEADER_LEN + body_len)
}

fn header_bytes(body_len: u32, crc: u32) -> [u8; HEADER_LEN] {
    let mut h = [0u8; HEADER_LEN];
    let (magic, rest) = h.split_at_mut(4);
    magic.copy_from_slice(&MAGIC);
    let (version, rest) = rest.split_at_mut(2);
    version.copy_from_slice(&VERSION.to_le_bytes());
    let (_reserved, rest) = rest.split_at_mut(2);
    let (len, crc_bytes) = rest.split_at_mut(4);
    len.copy_from_slice(&body_len.to_le_bytes());
    crc_bytes.copy_from_slice(&crc.to_le_bytes());
    h
}

fn write_body<V: ?Sized, M: Members<V>, const C: usize, const NAME: usize>(
    agent: &Agent<V, M, C, NAME>,
    w: &mut Writer<'_>,
) -> Result<(), Error> {
    w.put(&agent.config())?;
    let slots = agent.labels().slots();
    w.put(&(agent.labels().slots().count() as u32))?;
    for slot in slots {
        w.put(&slot)?;
    }
    let members = agent.members();
    w.put(&(members.count() as u32))?;
    for i in 0..members.count() {
        let m = members.get(i).ok_or(Error::Malformed("member"))?;
        let storage = m.storage();
        let header = MemberHeader {
            name: m.name(),
            dim: storage.dim() as u32,
            knn: *m.knn(),
            eviction: m.eviction(),
            instances: storage.len() as u32,
            quantization: storage.quantization(),
        };
        w.put(&header)?;
        w.put(m.calibration())?;
        for j in 0..storage.len() {
            let (label, features) = storage.instance(j).ok_or(Error::Malformed("instance"))?;
            w.put(&label.0)?;
            features.write_le(|bytes| w.raw(bytes))?;
        }
    }
    Ok(())
}

/// Serialises into an optional buffer; without one it only counts bytes.
struct Writer<'b> {
    buf: Option<&'b mut [u8]>,
    at: usize,
}

impl Writer<'_> {
    fn put<T: Serialize>(&mut self, value: &T) -> Result<(), Error> {
        let n = match &mut self.buf {
            None => postcard::experimental::serialized_size(value)
                .map_err(|_| Error::Malformed("unserialisable value"))?,
            Some(buf) => {
                let rest = buf.get_mut(self.at..).unwrap_or_default();
                let got = rest.len();
                postcard::to_slice(value, rest)
                    .map_err(|_| Error::BufferTooSmall {
                        needed: self.at + 1,
                        got: self.at + got,
                    })?
                    .len()
            }
        };
        self.at += n;
        Ok(())
    }

    fn raw(&mut self, bytes: &[u8]) -> Result<(), Error> {
        if let Some(buf) = &mut self.buf {
            let end = self.at + bytes.len();
            let got = buf.len();
            buf.get_mut(self.at..end)
                .ok_or(Error::BufferTooSmall { needed: end, got })?
                .copy_from_slice(bytes);
        }
        self.at += bytes.len();
        Ok(())
    }
}

/// A saved state whose header and checksum were verified and whose body decodes.
#[derive(Debug, Clone, Copy)]
pub struct SavedState<'a> {
    /// The format version it was saved in.
    pub version: u16,
    /// The agent settings.
    pub config: AgentConfig,
    labels: Reader<'a>,
    label_count: u32,
    members: Reader<'a>,
    member_count: u32,
}

/// One saved member: its header and the raw instance records.
#[derive(Debug, Clone, Copy)]
pub struct SavedMember<'a> {
    /// Settings and counts.
    pub header: MemberHeader<'a>,
    /// The calibration (`None` in a version-1 state, which did not save one).
    pub calibration: Option<Calibration>,
    instances: Reader<'a>,
}

impl<'a> SavedState<'a> {
    /// Verifies `bytes` (magic, version, length, checksum) and decodes the whole body.
    pub fn parse(bytes: &'a [u8]) -> Result<Self, Error> {
        let header = bytes.get(..HEADER_LEN).ok_or(Error::Truncated {
            needed: HEADER_LEN,
            got: bytes.len(),
        })?;
        if header.get(..4) != Some(&MAGIC[..]) {
            return Err(Error::BadMagic);
        }
        let field = |at: usize| header.get(at..at + 4).and_then(|b| b.try_into().ok());
        let version = header
            .get(4..6)
            .and_then(|b| b.try_into().ok())
            .map(u16::from_le_bytes);
        let version = version.ok_or(Error::BadMagic)?;
        if !(1..=VERSION).contains(&version) {
            return Err(Error::UnsupportedVersion { found: version });
        }
        // The reserved field is written as zero and not covered by the checksum: anything
        // else there is a corrupted header.
        if header.get(6..8) != Some(&[0u8, 0][..]) {
            return Err(Error::Malformed("reserved header bytes are not zero"));
        }
        let body_len = field(8).map(u32::from_le_bytes).ok_or(Error::BadMagic)? as usize;
        let crc = field(12).map(u32::from_le_bytes).ok_or(Error::BadMagic)?;
        let needed = HEADER_LEN.saturating_add(body_len);
        let body = bytes.get(HEADER_LEN..needed).ok_or(Error::Truncated {
            needed,
            got: bytes.len(),
        })?;
        if crc32(body) != crc {
            return Err(Error::ChecksumMismatch);
        }
        // A valid state followed by anything is not what was saved (a file appended to, or
        // two states concatenated): refused rather than loaded with the rest ignored.
        if bytes.len() > needed {
            return Err(Error::Malformed("bytes after the end of the saved state"));
        }
        let mut r = Reader {
            bytes: body,
            version,
        };
        let config: AgentConfig = if version == 1 {
            let old: AgentConfigV1 = r.take()?;
            AgentConfig {
                self_supervised: old.self_supervised,
                fusion: Fusion::Vote,
            }
        } else {
            r.take()?
        };
        let label_count: u32 = r.take()?;
        let labels = r;
        for _ in 0..label_count {
            let _: Option<&str> = r.take()?;
        }
        let member_count: u32 = r.take()?;
        let members = r;
        for _ in 0..member_count {
            SavedMember::take(&mut r)?;
        }
        if !r.bytes.is_empty() {
            return Err(Error::Malformed("trailing bytes after the last member"));
        }
        Ok(SavedState {
            version,
            config,
            labels,
            label_count,
            members,
            member_count,
        })
    }

    /// The label slots in id order (`None`: a forgotten category).
    pub fn labels(&self) -> impl Iterator<Item = Option<&'a str>> + 'a {
        let mut r = self.labels;
        (0..self.label_count).map_while(move |_| r.take().ok())
    }

    /// Number of label slots.
    pub fn label_slots(&self) -> usize {
        self.label_count as usize
    }

    /// The members in order.
    pub fn members(&self) -> impl Iterator<Item = SavedMember<'a>> + 'a {
        let mut r = self.members;
        (0..self.member_count).map_while(move |_| SavedMember::take(&mut r).ok())
    }

    /// Number of members.
    pub fn member_count(&self) -> usize {
        self.member_count as usize
    }
}

impl MemberHeader<'_> {
    /// Bytes of one instance record (checked when the state was parsed).
    fn record_len(&self) -> Result<usize, Error> {
        self.quantization
            .record_len(self.dim as usize)
            .ok_or(Error::Malformed("dimension"))
    }
}

impl<'a> SavedMember<'a> {
    fn take(r: &mut Reader<'a>) -> Result<Self, Error> {
        let header: MemberHeader<'a> = if r.version < 3 {
            let old: MemberHeaderV2<'a> = r.take()?;
            MemberHeader {
                name: old.name,
                dim: old.dim,
                knn: old.knn,
                eviction: old.eviction,
                instances: old.instances,
                quantization: Quantization::Off,
            }
        } else {
            r.take()?
        };
        let calibration = if r.version == 1 {
            None
        } else {
            Some(r.take()?)
        };
        let instances = *r;
        let record = header.record_len()?;
        for _ in 0..header.instances {
            let _: u16 = r.take()?;
            r.raw(record)?;
        }
        Ok(SavedMember {
            header,
            calibration,
            instances,
        })
    }

    /// The instances: category and the record as saved (the features as raw little-endian
    /// f32 bytes, or a quantised member's scale and codes), as [`Storage::push_le_bytes`]
    /// reads it.
    ///
    /// [`Storage::push_le_bytes`]: super::memory::Storage::push_le_bytes
    pub fn instances(&self) -> impl Iterator<Item = (CategoryId, &'a [u8])> + 'a {
        let mut r = self.instances;
        let record = self.header.record_len().unwrap_or(0);
        (0..self.header.instances).map_while(move |_| {
            let label: u16 = r.take().ok()?;
            Some((CategoryId(label), r.raw(record).ok()?))
        })
    }

    /// Instances per category id, counted into `counts` (index = id); ids beyond its length
    /// are ignored.
    pub fn count_per_category(&self, counts: &mut [usize]) {
        for (label, _) in self.instances() {
            if let Some(c) = counts.get_mut(usize::from(label.0)) {
                *c += 1;
            }
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Reader<'a> {
    bytes: &'a [u8],
    /// The format version of the state being read.
    version: u16,
}

impl<'a> Reader<'a> {
    fn take<T: Deserialize<'a>>(&mut self) -> Result<T, Error> {
        let (value, rest) = postcard::take_from_bytes(self.bytes)
            .map_err(|_| Error::Malformed("body does not decode"))?;
        self.bytes = rest;
        Ok(value)
    }

    fn raw(&mut self, n: usize) -> Result<&'a [u8], Error> {
        let (head, rest) = self
            .bytes
            .split_at_checked(n)
            .ok_or(Error::Malformed("instance record cut short"))?;
        self.bytes = rest;
        Ok(head)
    }
}

fn check_fits<V: ?Sized, M: Members<V>, const C: usize, const NAME: usize>(
    agent: &Agent<V, M, C, NAME>,
    state: &SavedState<'_>,
) -> Result<(), Error> {
    if state.label_slots() > C {
        return Err(Error::Malformed("more categories than the agent can hold"));
    }
    for name in state.labels().flatten() {
        if name.is_empty() || name.len() > NAME {
            return Err(Error::Malformed("category name does not fit the agent"));
        }
    }
    let members = agent.members();
    if state.member_count() != members.count() {
        return Err(Error::Malformed("saved members differ from the agent's"));
    }
    for (i, saved) in state.members().enumerate() {
        let m = members.get(i).ok_or(Error::Malformed("member count"))?;
        let h = saved.header;
        if h.knn.k == 0 || h.knn.k > MAX_K {
            return Err(Error::Malformed("saved member has k outside 1..=16"));
        }
        if h.name != m.name() || h.dim as usize != m.storage().dim() {
            return Err(Error::Malformed(
                "saved member has another representation or dimension",
            ));
        }
        if h.quantization != m.storage().quantization() {
            return Err(Error::Malformed(
                "saved member is quantised otherwise than the agent's memory",
            ));
        }
        if m.storage()
            .capacity()
            .is_some_and(|c| c < h.instances as usize)
        {
            return Err(Error::Malformed("saved member has more instances than fit"));
        }
        if saved
            .instances()
            .any(|(label, _)| usize::from(label.0) >= state.label_slots())
        {
            return Err(Error::Malformed(
                "instance refers to a category that does not exist",
            ));
        }
    }
    Ok(())
}

/// CRC-32/IEEE (reflected, polynomial 0xEDB88320), the checksum of zip and PNG.
pub fn crc32(bytes: &[u8]) -> u32 {
    const TABLE: [u32; 256] = {
        let mut table = [0u32; 256];
        let mut i = 0;
        while i < 256 {
            let mut c = i as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
                k += 1;
            }
            table[i] = c;
            i += 1;
        }
        table
    };
    !bytes.iter().fold(!0u32, |c, &b| {
        let index = usize::from((c as u8) ^ b);
        TABLE.get(index).copied().unwrap_or(0) ^ (c >> 8)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learning::agent::tests::{TestLearner, learner};

    type TestAgent<'a> = Agent<[f32; 2], [&'a mut dyn Member<[f32; 2], Error = Error>; 2], 4, 16>;

    fn taught<'a>(a: &'a mut TestLearner, b: &'a mut TestLearner) -> TestAgent<'a> {
        let mut agent = Agent::new(
            [a as _, b as _],
            AgentConfig {
                self_supervised: true,
                fusion: Fusion::Distance,
            },
        )
        .unwrap();
        agent
            .teach("cup", &[&[0.0, 0.0], &[0.1, 0.0], &[0.0, 0.1]])
            .unwrap();
        agent
            .teach("bowl", &[&[5.0, 5.0], &[5.1, 5.0], &[5.0, 5.1]])
            .unwrap();
        let mug = agent.teach("mug", &[&[9.0, 0.0]]).unwrap();
        agent.forget_category(mug).unwrap(); // leaves an empty slot to round-trip
        agent
    }

    fn saved(agent: &TestAgent<'_>) -> ([u8; 512], usize) {
        let mut buf = [0u8; 512];
        let n = agent.save(&mut buf).unwrap();
        assert_eq!(n, agent.saved_len().unwrap());
        (buf, n)
    }

    #[test]
    fn round_trip_restores_everything_and_same_answers() {
        let (mut a, mut b) = (learner(None), learner(Some(2.0)));
        let agent = taught(&mut a, &mut b);
        let (buf, n) = saved(&agent);
        let (mut c, mut d) = (learner(None), learner(None));
        let mut fresh: TestAgent<'_> =
            Agent::new([&mut c as _, &mut d as _], AgentConfig::default()).unwrap();
        fresh.load(&buf[..n]).unwrap();
        assert_eq!(fresh.config(), agent.config());
        assert_eq!(fresh.labels(), agent.labels());
        for i in 0..2 {
            let (x, y) = (
                agent.members().get(i).unwrap(),
                fresh.members().get(i).unwrap(),
            );
            assert_eq!(x.knn(), y.knn());
            assert_eq!(x.calibration(), y.calibration());
            assert_eq!(x.storage().len(), y.storage().len());
            for j in 0..x.storage().len() {
                assert_eq!(x.storage().instance(j), y.storage().instance(j));
            }
        }
        assert_eq!(
            fresh.members().get(1).unwrap().knn().unknown,
            crate::learning::unknown::UnknownThreshold::Fixed(2.0)
        );
        assert_eq!(fresh.config().fusion, Fusion::Distance);
        assert!(fresh.members().get(0).unwrap().calibration().within.count > 0);
        drop(agent);
        let (mut a2, mut b2) = (learner(None), learner(Some(2.0)));
        let mut original = taught(&mut a2, &mut b2);
        for q in [[0.05, 0.0], [4.9, 5.2], [2.4, 2.6]] {
            assert_eq!(
                original.ask(&q).unwrap().verdict,
                fresh.ask(&q).unwrap().verdict
            );
        }
        // The generic reader sees the same.
        let state = SavedState::parse(&buf[..n]).unwrap();
        let names: std::vec::Vec<_> = state.labels().collect();
        assert_eq!(names, [Some("cup"), Some("bowl"), None]);
        let m: std::vec::Vec<_> = state.members().collect();
        assert_eq!(
            (m.len(), m[0].header.name, m[0].header.instances),
            (2, "identity", 6)
        );
        let mut counts = [0usize; 3];
        m[0].count_per_category(&mut counts);
        assert_eq!(counts, [3, 3, 0]);
    }

    fn load_error(bytes: &[u8]) -> Error {
        let (mut c, mut d) = (learner(None), learner(None));
        let mut fresh: TestAgent<'_> =
            Agent::new([&mut c as _, &mut d as _], AgentConfig::default()).unwrap();
        fresh.teach("keep", &[&[1.0, 1.0]]).unwrap();
        let err = fresh.load(bytes).unwrap_err();
        // A failed load changes nothing.
        assert_eq!(fresh.labels().find("keep"), Some(CategoryId(0)));
        assert_eq!(fresh.members().get(0).unwrap().storage().len(), 1);
        err
    }

    #[test]
    fn every_corruption_has_its_own_error() {
        let (mut a, mut b) = (learner(None), learner(None));
        let agent = taught(&mut a, &mut b);
        let (buf, n) = saved(&agent);
        let good = &buf[..n];

        let mut bad = good.to_vec();
        bad[0] = b'X';
        assert_eq!(load_error(&bad), Error::BadMagic);

        let mut bad = good.to_vec();
        bad[4] = 9;
        assert_eq!(load_error(&bad), Error::UnsupportedVersion { found: 9 });

        assert_eq!(
            load_error(&good[..n - 1]),
            Error::Truncated {
                needed: n,
                got: n - 1
            }
        );
        assert_eq!(
            load_error(&good[..3]),
            Error::Truncated {
                needed: HEADER_LEN,
                got: 3
            }
        );
        assert_eq!(
            load_error(&[]),
            Error::Truncated {
                needed: HEADER_LEN,
                got: 0
            }
        );

        for at in [HEADER_LEN, HEADER_LEN + 5, n - 1] {
            let mut bad = good.to_vec();
            bad[at] ^= 0x40;
            assert_eq!(load_error(&bad), Error::ChecksumMismatch, "flip at {at}");
        }

        let mut bad = good.to_vec();
        bad[6] = 1;
        assert_eq!(
            load_error(&bad),
            Error::Malformed("reserved header bytes are not zero")
        );

        // A body with a valid checksum that does not decode.
        let garbage = [0xFFu8; 7];
        let mut bad = header_bytes(garbage.len() as u32, crc32(&garbage)).to_vec();
        bad.extend_from_slice(&garbage);
        assert!(matches!(load_error(&bad), Error::Malformed(_)));
    }

    /// A version-1 state (no fusion, no calibration) loads: fusion `Vote`, and the
    /// calibration rebuilt from the memory equals the one teaching the same views built.
    #[test]
    fn version_1_states_load_and_are_recalibrated() {
        let (mut a, mut b) = (learner(None), learner(Some(2.0)));
        let agent = taught(&mut a, &mut b);
        // Write the same state as version 1 did.
        let mut body = std::vec::Vec::new();
        let mut put = |bytes: &[u8]| body.extend_from_slice(bytes);
        let enc = |v: &dyn erased::Put| v.bytes();
        put(&enc(&AgentConfigV1 {
            self_supervised: true,
        }));
        let slots: std::vec::Vec<_> = agent.labels().slots().collect();
        put(&enc(&(slots.len() as u32)));
        for slot in &slots {
            put(&enc(slot));
        }
        put(&enc(&2u32));
        for i in 0..2 {
            let m = agent.members().get(i).unwrap();
            let s = m.storage();
            put(&enc(&MemberHeaderV2 {
                name: m.name(),
                dim: s.dim() as u32,
                knn: *m.knn(),
                eviction: m.eviction(),
                instances: s.len() as u32,
            }));
            for j in 0..s.len() {
                let (label, features) = s.instance(j).unwrap();
                put(&enc(&label.0));
                features
                    .write_le(|b| {
                        put(b);
                        Ok::<(), ()>(())
                    })
                    .unwrap();
            }
        }
        let mut v1 = header_bytes(body.len() as u32, crc32(&body)).to_vec();
        v1[4..6].copy_from_slice(&1u16.to_le_bytes());
        v1.extend_from_slice(&body);
        let state = SavedState::parse(&v1).unwrap();
        assert_eq!(state.version, 1);
        assert!(state.members().all(|m| m.calibration.is_none()));
        let (mut c, mut d) = (learner(None), learner(None));
        let mut fresh: TestAgent<'_> =
            Agent::new([&mut c as _, &mut d as _], AgentConfig::default()).unwrap();
        fresh.load(&v1).unwrap();
        assert_eq!(fresh.config().fusion, Fusion::Vote);
        assert!(fresh.config().self_supervised);
        assert_eq!(
            fresh.members().get(1).unwrap().knn().unknown,
            crate::learning::unknown::UnknownThreshold::Fixed(2.0)
        );
        // No calibration was saved and none is used (no `Auto` member, fusion `Vote`); a host
        // that switches a member to `Auto` recalibrates, from the memory as loaded.
        assert_eq!(fresh.members().get(0).unwrap().calibration().instances, 0);
        fresh.members_mut()[0].knn_mut().unknown = crate::learning::unknown::UnknownThreshold::Auto;
        fresh.recalibrate(false);
        let mut expected = Calibration::new();
        let m = fresh.members().get(0).unwrap();
        expected.rebuild(m.storage(), m.knn().distance);
        assert_eq!(*m.calibration(), expected);
        assert_eq!(expected.within.count, 6);
        assert_eq!(
            *fresh.members().get(1).unwrap().calibration(),
            Calibration::new()
        );
    }

    mod erased {
        /// Postcard bytes of any serialisable value (the test's version-1 writer).
        pub trait Put {
            fn bytes(&self) -> std::vec::Vec<u8>;
        }
        impl<T: serde::Serialize> Put for T {
            fn bytes(&self) -> std::vec::Vec<u8> {
                let mut buf = [0u8; 256];
                postcard::to_slice(self, &mut buf).unwrap().to_vec()
            }
        }
    }

    #[test]
    fn trailing_bytes_after_a_valid_state_are_refused() {
        let (mut a, mut b) = (learner(None), learner(None));
        let agent = taught(&mut a, &mut b);
        let (buf, n) = saved(&agent);
        let mut longer = buf[..n].to_vec();
        longer.push(0);
        assert_eq!(
            load_error(&longer),
            Error::Malformed("bytes after the end of the saved state")
        );
        assert!(SavedState::parse(&buf[..n]).is_ok());
    }

    /// A quantised member saves its codes and scales and reloads them exactly; a memory of
    /// another quantisation refuses the state.
    #[test]
    fn quantised_members_round_trip_exactly_and_mismatches_are_refused() {
        use crate::learning::{
            agent::tests::Identity, knn::KnnParams, learner::Learner, memory::FixedMemory,
        };
        type U8Learner = Learner<Identity, FixedMemory<8, 2, u8>, [f32; 2]>;
        let u8_learner = || -> U8Learner {
            Learner::new(Identity, FixedMemory::new(), KnnParams::default(), [0.0; 2]).unwrap()
        };
        let (mut a, mut b) = (learner(None), u8_learner());
        let mut agent: Agent<[f32; 2], [&mut dyn Member<[f32; 2], Error = Error>; 2], 4, 16> =
            Agent::new([&mut a as _, &mut b as _], AgentConfig::default()).unwrap();
        agent.teach("cup", &[&[0.0, 0.3], &[0.1, 0.0]]).unwrap();
        agent.teach("bowl", &[&[5.0, 5.2]]).unwrap();
        let mut buf = [0u8; 512];
        let n = agent.save(&mut buf).unwrap();
        let state = SavedState::parse(&buf[..n]).unwrap();
        let headers: std::vec::Vec<_> = state.members().map(|m| m.header.quantization).collect();
        assert_eq!(headers, [Quantization::Off, Quantization::U8]);
        // u8 records: 8 bytes of scale and 2 codes.
        let record = state
            .members()
            .nth(1)
            .unwrap()
            .instances()
            .next()
            .unwrap()
            .1;
        assert_eq!(record.len(), 10);

        let (mut c, mut d) = (learner(None), u8_learner());
        let mut fresh: Agent<[f32; 2], [&mut dyn Member<[f32; 2], Error = Error>; 2], 4, 16> =
            Agent::new([&mut c as _, &mut d as _], AgentConfig::default()).unwrap();
        fresh.load(&buf[..n]).unwrap();
        for j in 0..3 {
            assert_eq!(
                fresh.members().get(1).unwrap().storage().instance(j),
                agent.members().get(1).unwrap().storage().instance(j)
            );
        }
        let mut again = [0u8; 512];
        assert_eq!(fresh.save(&mut again), Ok(n));
        assert_eq!(
            again[..n],
            buf[..n],
            "a reloaded state saves the same bytes"
        );

        // Loaded into full-precision memories: refused, nothing changed.
        let (mut e, mut f) = (learner(None), learner(None));
        let mut other: TestAgent<'_> =
            Agent::new([&mut e as _, &mut f as _], AgentConfig::default()).unwrap();
        assert_eq!(
            other.load(&buf[..n]),
            Err(Error::Malformed(
                "saved member is quantised otherwise than the agent's memory"
            ))
        );
        assert_eq!(other.members().get(1).unwrap().storage().len(), 0);
    }

    /// No single corrupted byte goes unnoticed, wherever it is: header or body.
    #[test]
    fn every_single_byte_corruption_is_refused() {
        let (mut a, mut b) = (learner(None), learner(None));
        let agent = taught(&mut a, &mut b);
        let (buf, n) = saved(&agent);
        for at in 0..n {
            for x in [0x01u8, 0x80, 0xFF] {
                let mut bad = buf[..n].to_vec();
                bad[at] ^= x;
                let err = load_error(&bad);
                let expected = match at {
                    0..4 => matches!(err, Error::BadMagic),
                    // 3 ^ 1 is version 2, whose member layout the body does not decode as.
                    4 if x == 0x01 => matches!(err, Error::Malformed(_)),
                    4..6 => matches!(err, Error::UnsupportedVersion { .. }),
                    6..8 => matches!(err, Error::Malformed(_)),
                    // A changed length cuts the body short or runs past the end.
                    8..12 => matches!(err, Error::ChecksumMismatch | Error::Truncated { .. }),
                    _ => err == Error::ChecksumMismatch,
                };
                assert!(expected, "byte {at} ^ {x:#04x}: {err:?}");
            }
        }
    }

    /// A state whose checksum is right but whose k is out of range (written by a buggy
    /// writer) is refused instead of loading a learner that cannot answer.
    #[test]
    fn saved_k_out_of_range_is_refused() {
        let (mut a, mut b) = (learner(None), learner(None));
        a.params.k = 0;
        b.params.k = MAX_K + 1;
        let mut agent: TestAgent<'_> =
            Agent::new([&mut a as _, &mut b as _], AgentConfig::default()).unwrap();
        agent.teach("cup", &[&[0.0, 0.0]]).unwrap();
        let (buf, n) = saved(&agent);
        assert_eq!(
            load_error(&buf[..n]),
            Error::Malformed("saved member has k outside 1..=16")
        );
    }

    #[test]
    fn state_of_another_agent_shape_is_refused() {
        let (mut a, mut b) = (learner(None), learner(None));
        let agent = taught(&mut a, &mut b);
        let (buf, n) = saved(&agent);
        let mut c = learner(None);
        let mut one: Agent<[f32; 2], [&mut dyn Member<[f32; 2], Error = Error>; 1], 4, 16> =
            Agent::new([&mut c as _], AgentConfig::default()).unwrap();
        assert!(matches!(one.load(&buf[..n]), Err(Error::Malformed(_))));
        let (mut c, mut d) = (learner(None), learner(None));
        let mut small: Agent<[f32; 2], [&mut dyn Member<[f32; 2], Error = Error>; 2], 2, 16> =
            Agent::new([&mut c as _, &mut d as _], AgentConfig::default()).unwrap();
        assert!(matches!(small.load(&buf[..n]), Err(Error::Malformed(_))));
    }

    #[test]
    fn small_buffer_is_an_error() {
        let (mut a, mut b) = (learner(None), learner(None));
        let agent = taught(&mut a, &mut b);
        let mut buf = [0u8; 20];
        let needed = agent.saved_len().unwrap();
        assert_eq!(
            agent.save(&mut buf),
            Err(Error::BufferTooSmall { needed, got: 20 })
        );
    }

    proptest::proptest! {
        /// Loading never panics, whatever the bytes: random ones, and valid states with bytes
        /// flipped, cut or appended (the header's checksum is recomputed half of the time so
        /// that the body decoder itself is exercised).
        #[test]
        fn load_never_panics(
            noise in proptest::collection::vec(proptest::num::u8::ANY, 0..300),
            flips in proptest::collection::vec((0usize..400, 1u8..=255), 0..6),
            cut in 0usize..400,
            fix_crc in proptest::bool::ANY,
        ) {
            let _ = SavedState::parse(&noise);
            let (mut a, mut b) = (learner(None), learner(None));
            let agent = taught(&mut a, &mut b);
            let (buf, n) = saved(&agent);
            let mut bytes = buf[..n].to_vec();
            for (at, x) in flips {
                let i = at % bytes.len();
                bytes[i] ^= x;
            }
            bytes.truncate(cut.max(1).min(bytes.len()));
            bytes.extend_from_slice(&noise);
            if fix_crc && bytes.len() >= HEADER_LEN {
                let body = bytes[HEADER_LEN..].to_vec();
                let header = header_bytes(body.len() as u32, crc32(&body));
                bytes[..HEADER_LEN].copy_from_slice(&header);
            }
            let (mut c, mut d) = (learner(None), learner(None));
            let mut fresh: TestAgent<'_> =
                Agent::new([&mut c as _, &mut d as _], AgentConfig::default()).unwrap();
            if fresh.load(&bytes).is_err() {
                proptest::prop_assert!(fresh.labels().is_empty());
            }
        }
    }

    #[test]
    fn crc32_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }
}
