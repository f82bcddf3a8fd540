//! Where the controller's objects and tables live.
//!
//! With `std` (the desktop, the browser, Python) on the heap: [`Own`] is `Box`, [`List`]
//! is `Vec`, [`Seq`] is `Vec` and [`Text`] is `String`.
//!
//! Without `std` (a board) there is no heap and no allocator:
//!
//! - the settings' sequences and names are [`Bounded`] and [`Str`], fixed-capacity
//!   values (the same bytes on the link as a `Vec` and a `String`), so decoding the
//!   settings allocates nothing;
//! - the controller's objects and tables ([`Own`], [`List`]), whose sizes the settings
//!   fix, are placed once in a region of static memory the firmware hands in
//!   ([`provide`]) before it builds the controller, and the region is sealed
//!   ([`seal`]) before the first step. Nothing placed is ever freed or moved, and a
//!   placement after the seal (or past the region's end) is a panic the board reports:
//!   the run's steps provably place nothing.
//!
//! The same code builds the controller on every target; only these types differ.

#[cfg(feature = "std")]
mod imp {
    /// An owned value (`Box` with `std`).
    pub type Own<T> = Box<T>;
    /// A table whose length the settings fix (`Vec` with `std`).
    pub type List<T> = Vec<T>;
    /// A sequence in the settings (`Vec` with `std`; at most `N` entries on a board).
    pub type Seq<T, const N: usize> = Vec<T>;
    /// A name in the settings (`String` with `std`; at most [`super::TEXT_CAPACITY`] bytes on a board).
    pub type Text = String;

    /// `v`, owned.
    #[inline]
    pub fn own<T>(v: T) -> Own<T> {
        Box::new(v)
    }

    /// The table `f(0), .., f(n - 1)`.
    pub fn list_from_fn<T>(n: usize, f: impl FnMut(usize) -> T) -> List<T> {
        (0..n).map(f).collect()
    }

    /// The table `f(0), .., f(n - 1)`, unless an entry is `None`.
    pub fn try_list<T>(n: usize, f: impl FnMut(usize) -> Option<T>) -> Option<List<T>> {
        (0..n).map(f).collect()
    }

    /// A sequence of the settings from a slice.
    pub fn seq_of<T: Clone>(items: &[T]) -> Vec<T> {
        items.to_vec()
    }

    /// A name of the settings (`s`).
    pub fn text_of(s: &str) -> Text {
        s.into()
    }
}

#[cfg(not(feature = "std"))]
mod imp {
    use super::Region;
    use super::{Bounded, Str, TEXT_CAPACITY};
    use core::cell::UnsafeCell;
    use core::mem::{size_of, MaybeUninit};
    use core::ops::{Deref, DerefMut};

    /// A sequence in the settings, at most `N` entries on a board.
    pub type Seq<T, const N: usize> = Bounded<T, N>;
    /// A name in the settings, at most [`TEXT_CAPACITY`] bytes on a board.
    pub type Text = Str<TEXT_CAPACITY>;

    struct Cell(UnsafeCell<Region>);

    // SAFETY: a board has one thread and no interrupt builds a controller.
    unsafe impl Sync for Cell {}

    static REGION: Cell = Cell(UnsafeCell::new(Region::EMPTY));

    fn region() -> &'static mut Region {
        // SAFETY: one thread; no reference to the region outlives a call here.
        unsafe { &mut *REGION.0.get() }
    }

    /// Hand the region in: the controller's objects and tables are placed in `memory`.
    /// Once per start, before the controller is built.
    pub fn provide(memory: &'static mut [MaybeUninit<u8>]) {
        *region() = Region::new(memory);
    }

    /// End placement: from now on a placement is a panic. Returns the bytes placed.
    pub fn seal() -> usize {
        region().seal()
    }

    /// Bytes placed so far.
    pub fn used() -> usize {
        region().used()
    }

    fn reserve<T>(n: usize) -> Option<*mut T> {
        region().reserve::<T>(n)
    }

    #[cold]
    fn full(bytes: usize) -> ! {
        let r = region();
        if r.sealed {
            panic!("the controller placed {bytes} bytes after its start");
        }
        panic!(
            "the controller's memory is full ({} of {} bytes placed, {bytes} more asked for)",
            r.used(),
            r.len()
        )
    }

    /// An owned value, placed in the region (never freed: a board runs one controller
    /// per start).
    pub struct Own<T: ?Sized + 'static>(&'static mut T);

    impl<T: ?Sized> Own<T> {
        /// The value at `r` (see [`super::own_as`]).
        #[inline]
        pub fn from_static(r: &'static mut T) -> Self {
            Self(r)
        }
    }

    /// `v`, placed.
    pub fn place<T>(v: T) -> &'static mut T {
        let Some(p) = reserve::<T>(1) else {
            full(size_of::<T>())
        };
        // SAFETY: `p` is aligned room for one `T` that nothing else uses.
        unsafe {
            p.write(v);
            &mut *p
        }
    }

    /// `v`, owned.
    #[inline]
    pub fn own<T>(v: T) -> Own<T> {
        Own(place(v))
    }

    impl<T: ?Sized> Deref for Own<T> {
        type Target = T;
        #[inline]
        fn deref(&self) -> &T {
            self.0
        }
    }

    impl<T: ?Sized> DerefMut for Own<T> {
        #[inline]
        fn deref_mut(&mut self) -> &mut T {
            self.0
        }
    }

    impl<T: ?Sized> AsRef<T> for Own<T> {
        fn as_ref(&self) -> &T {
            self.0
        }
    }

    impl<T: ?Sized> AsMut<T> for Own<T> {
        fn as_mut(&mut self) -> &mut T {
            self.0
        }
    }

    impl<T: Clone> Clone for Own<T> {
        fn clone(&self) -> Self {
            own(self.0.clone())
        }
    }

    impl<T: ?Sized + core::fmt::Debug> core::fmt::Debug for Own<T> {
        fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
            (**self).fmt(f)
        }
    }

    impl<T: ?Sized + PartialEq> PartialEq for Own<T> {
        fn eq(&self, other: &Self) -> bool {
            **self == **other
        }
    }

    /// A table whose length the settings fix, placed in the region.
    pub struct List<T: 'static>(&'static mut [T]);

    impl<T> List<T> {
        /// The empty table (places nothing).
        pub fn new() -> Self {
            Self(&mut [])
        }
    }

    impl<T> Default for List<T> {
        fn default() -> Self {
            Self::new()
        }
    }

    impl<T> Deref for List<T> {
        type Target = [T];
        #[inline]
        fn deref(&self) -> &[T] {
            self.0
        }
    }

    impl<T> DerefMut for List<T> {
        #[inline]
        fn deref_mut(&mut self) -> &mut [T] {
            self.0
        }
    }

    impl<T: Clone> Clone for List<T> {
        fn clone(&self) -> Self {
            list_from_fn(self.0.len(), |i| self.0[i].clone())
        }
    }

    impl<T: core::fmt::Debug> core::fmt::Debug for List<T> {
        fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
            self.0.fmt(f)
        }
    }

    impl<T: PartialEq> PartialEq for List<T> {
        fn eq(&self, other: &Self) -> bool {
            *self.0 == *other.0
        }
    }

    /// The table `f(0), .., f(n - 1)`, unless an entry is `None` or the region has no
    /// room for it (then the region is as before).
    pub fn try_list<T>(n: usize, mut f: impl FnMut(usize) -> Option<T>) -> Option<List<T>> {
        if n == 0 {
            return Some(List::new());
        }
        let before = region().used();
        let p = reserve::<T>(n)?;
        for i in 0..n {
            match f(i) {
                // SAFETY: entry `i` of the room reserved for `n`.
                Some(v) => unsafe { p.add(i).write(v) },
                None => {
                    // The entries written are tables of numbers: forgetting them is fine.
                    region().rewind(before);
                    return None;
                }
            }
        }
        // SAFETY: all `n` entries are written.
        Some(List(unsafe { core::slice::from_raw_parts_mut(p, n) }))
    }

    /// The table `f(0), .., f(n - 1)` (a panic the board reports if there is no room).
    pub fn list_from_fn<T>(n: usize, mut f: impl FnMut(usize) -> T) -> List<T> {
        if n == 0 {
            return List::new();
        }
        let Some(p) = reserve::<T>(n) else {
            full(n * size_of::<T>())
        };
        for i in 0..n {
            // SAFETY: entry `i` of the room reserved for `n`.
            unsafe { p.add(i).write(f(i)) };
        }
        // SAFETY: all `n` entries are written.
        List(unsafe { core::slice::from_raw_parts_mut(p, n) })
    }

    /// A sequence of the settings from a slice (cut at `N`).
    pub fn seq_of<T: Copy, const N: usize>(items: &[T]) -> Seq<T, N> {
        let mut s = Seq::new();
        for &v in items.iter().take(N) {
            let _ = s.push(v);
        }
        s
    }

    /// A name of the settings (`s`, cut at [`TEXT_CAPACITY`] bytes).
    pub fn text_of(s: &str) -> Text {
        Str::cut(s)
    }
}

pub use imp::*;

/// Most bytes of a name in the settings a board takes (a machine's id, a family's name).
pub const TEXT_CAPACITY: usize = 64;

/// A region of memory that values are placed in once, in order, and never freed (a
/// board's: see the module's text). It hands out aligned room; the placing is [`Own`]'s
/// and [`List`]'s.
#[cfg_attr(feature = "std", allow(dead_code))]
struct Region {
    start: usize,
    end: usize,
    top: usize,
    sealed: bool,
}

#[cfg_attr(feature = "std", allow(dead_code))]
impl Region {
    /// No memory: every reservation fails.
    const EMPTY: Self = Self {
        start: 0,
        end: 0,
        top: 0,
        sealed: false,
    };

    /// The region over `memory`.
    fn new(memory: &'static mut [MaybeUninit<u8>]) -> Self {
        let start = memory.as_mut_ptr() as usize;
        Self {
            start,
            end: start + memory.len(),
            top: start,
            sealed: false,
        }
    }

    /// Bytes it spans.
    fn len(&self) -> usize {
        self.end - self.start
    }

    /// Bytes reserved so far (alignment padding included).
    fn used(&self) -> usize {
        self.top - self.start
    }

    /// End reservations; the bytes reserved.
    fn seal(&mut self) -> usize {
        self.sealed = true;
        self.used()
    }

    /// Give back everything reserved after the first `used` bytes.
    fn rewind(&mut self, used: usize) {
        self.top = self.start + used.min(self.used());
    }

    /// Room for `n` values of `T`, aligned for `T`, or `None` (sealed, or not enough
    /// left: then nothing is reserved).
    fn reserve<T>(&mut self, n: usize) -> Option<*mut T> {
        if self.sealed {
            return None;
        }
        let align = core::mem::align_of::<T>();
        let at = self.top.checked_add(align - 1)? & !(align - 1);
        let end = at.checked_add(core::mem::size_of::<T>().checked_mul(n)?)?;
        if end > self.end {
            return None;
        }
        self.top = end;
        Some(at as *mut T)
    }
}

/// `v`, owned as the trait object `$t` (`Box<dyn ..>` with `std`; placed on a board).
macro_rules! own_as {
    ($v:expr, $t:ty) => {{
        #[cfg(feature = "std")]
        let o: $crate::store::Own<$t> = ::std::boxed::Box::new($v);
        #[cfg(not(feature = "std"))]
        let o: $crate::store::Own<$t> =
            $crate::store::Own::<$t>::from_static($crate::store::place($v));
        o
    }};
}
pub(crate) use own_as;

use core::mem::MaybeUninit;
use core::ops::{Deref, DerefMut};

/// At most `N` values of a `Copy` type, held inline: a board's sequences in the
/// settings. It crosses the link as a `Vec` does (a length, then the entries).
#[derive(Clone, Copy)]
pub struct Bounded<T: Copy, const N: usize> {
    len: usize,
    items: [MaybeUninit<T>; N],
}

impl<T: Copy, const N: usize> Bounded<T, N> {
    /// The empty sequence.
    pub const fn new() -> Self {
        Self {
            len: 0,
            items: [const { MaybeUninit::uninit() }; N],
        }
    }

    /// Add `v` at the end, or give it back when the sequence is full.
    pub fn push(&mut self, v: T) -> Result<(), T> {
        if self.len == N {
            return Err(v);
        }
        self.items[self.len] = MaybeUninit::new(v);
        self.len += 1;
        Ok(())
    }
}

impl<T: Copy, const N: usize> Default for Bounded<T, N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Copy, const N: usize> Deref for Bounded<T, N> {
    type Target = [T];
    #[inline]
    fn deref(&self) -> &[T] {
        // SAFETY: the first `len` entries are written.
        unsafe { core::slice::from_raw_parts(self.items.as_ptr().cast(), self.len) }
    }
}

impl<T: Copy, const N: usize> DerefMut for Bounded<T, N> {
    #[inline]
    fn deref_mut(&mut self) -> &mut [T] {
        // SAFETY: the first `len` entries are written.
        unsafe { core::slice::from_raw_parts_mut(self.items.as_mut_ptr().cast(), self.len) }
    }
}

impl<T: Copy + core::fmt::Debug, const N: usize> core::fmt::Debug for Bounded<T, N> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        (**self).fmt(f)
    }
}

impl<T: Copy + PartialEq, const N: usize> PartialEq for Bounded<T, N> {
    fn eq(&self, other: &Self) -> bool {
        **self == **other
    }
}

impl<T: Copy + serde::Serialize, const N: usize> serde::Serialize for Bounded<T, N> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.iter())
    }
}

impl<'de, T: Copy + serde::Deserialize<'de>, const N: usize> serde::Deserialize<'de>
    for Bounded<T, N>
{
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Entries<T, const N: usize>(core::marker::PhantomData<T>);
        impl<'de, T: Copy + serde::Deserialize<'de>, const N: usize> serde::de::Visitor<'de>
            for Entries<T, N>
        {
            type Value = Bounded<T, N>;
            fn expecting(&self, f: &mut core::fmt::Formatter) -> core::fmt::Result {
                write!(f, "at most {N} entries")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<Self::Value, A::Error> {
                let mut out = Bounded::new();
                while let Some(v) = seq.next_element()? {
                    if out.push(v).is_err() {
                        return Err(serde::de::Error::invalid_length(N + 1, &self));
                    }
                }
                Ok(out)
            }
        }
        d.deserialize_seq(Entries::<T, N>(core::marker::PhantomData))
    }
}

/// At most `N` bytes of UTF-8, held inline: a board's names in the settings. It crosses
/// the link as a `String` does.
#[derive(Clone, PartialEq)]
pub struct Str<const N: usize>(Bounded<u8, N>);

impl<const N: usize> Str<N> {
    /// `s`, cut at a character boundary to fit.
    pub fn cut(s: &str) -> Self {
        let mut n = s.len().min(N);
        while !s.is_char_boundary(n) {
            n -= 1;
        }
        let mut b = Bounded::new();
        for &c in &s.as_bytes()[..n] {
            let _ = b.push(c);
        }
        Self(b)
    }
}

impl<const N: usize> Deref for Str<N> {
    type Target = str;
    fn deref(&self) -> &str {
        // SAFETY: only whole characters of a `str` are ever pushed.
        unsafe { core::str::from_utf8_unchecked(&self.0) }
    }
}

impl<const N: usize> core::fmt::Debug for Str<N> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        (**self).fmt(f)
    }
}

impl<const N: usize> core::fmt::Display for Str<N> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        (**self).fmt(f)
    }
}

impl<const N: usize> serde::Serialize for Str<N> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self)
    }
}

impl<'de, const N: usize> serde::Deserialize<'de> for Str<N> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Name<const N: usize>;
        impl<const N: usize> serde::de::Visitor<'_> for Name<N> {
            type Value = Str<N>;
            fn expecting(&self, f: &mut core::fmt::Formatter) -> core::fmt::Result {
                write!(f, "a name of at most {N} bytes")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Self::Value, E> {
                if v.len() > N {
                    return Err(E::invalid_length(v.len(), &self));
                }
                Ok(Str::cut(v))
            }
        }
        d.deserialize_str(Name::<N>)
    }
}

/// A queue of at most a fixed number of values (a delay line), in a [`List`].
pub struct Ring<T: Copy + 'static> {
    items: List<T>,
    head: usize,
    len: usize,
}

impl<T: Copy + Default> Ring<T> {
    /// A queue of at most `capacity` values.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            items: list_from_fn(capacity, |_| T::default()),
            head: 0,
            len: 0,
        }
    }
}

impl<T: Copy> Ring<T> {
    /// Values queued.
    #[inline]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Is nothing queued?
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Most values it holds.
    #[inline]
    pub fn capacity(&self) -> usize {
        self.items.len()
    }

    /// Forget every value.
    pub fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
    }

    /// Queue `v` at the back; when full the front value is dropped to make room.
    pub fn push_back(&mut self, v: T) {
        let cap = self.items.len();
        if cap == 0 {
            return;
        }
        if self.len == cap {
            self.head = (self.head + 1) % cap;
            self.len -= 1;
        }
        self.items[(self.head + self.len) % cap] = v;
        self.len += 1;
    }

    /// Take the front value.
    pub fn pop_front(&mut self) -> Option<T> {
        if self.len == 0 {
            return None;
        }
        let v = self.items[self.head];
        self.head = (self.head + 1) % self.items.len();
        self.len -= 1;
        Some(v)
    }

    /// The `i`-th value from the front.
    #[inline]
    pub fn get(&self, i: usize) -> Option<&T> {
        (i < self.len).then(|| &self.items[(self.head + i) % self.items.len()])
    }

    /// The front value.
    pub fn front(&self) -> Option<&T> {
        self.get(0)
    }

    /// The back value.
    pub fn back(&self) -> Option<&T> {
        self.len.checked_sub(1).and_then(|i| self.get(i))
    }

    /// The values, front first.
    pub fn iter(&self) -> impl DoubleEndedIterator<Item = &T> + '_ {
        (0..self.len).map(move |i| &self.items[(self.head + i) % self.items.len()])
    }
}

impl<T: Copy> core::ops::Index<usize> for Ring<T> {
    type Output = T;
    #[inline]
    fn index(&self, i: usize) -> &T {
        assert!(i < self.len, "index {i} of a queue of {}", self.len);
        &self.items[(self.head + i) % self.items.len()]
    }
}

impl<T: Copy> Clone for Ring<T> {
    fn clone(&self) -> Self {
        Self {
            items: self.items.clone(),
            head: self.head,
            len: self.len,
        }
    }
}

impl<T: Copy + core::fmt::Debug> core::fmt::Debug for Ring<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::collections::VecDeque;

    fn region(bytes: usize) -> Region {
        Region::new(Box::leak(
            vec![MaybeUninit::uninit(); bytes].into_boxed_slice(),
        ))
    }

    #[test]
    fn a_region_hands_out_aligned_disjoint_room_until_it_is_full_or_sealed() {
        let mut r = region(100);
        let a = r.reserve::<u8>(3).unwrap() as usize;
        let b = r.reserve::<f64>(2).unwrap() as usize;
        assert_eq!(b % 8, 0);
        assert!(
            b >= a + 3 && b - (a + 3) < 8,
            "padding only to the alignment"
        );
        assert_eq!(r.used(), b + 16 - r.start);
        // Not enough left: nothing reserved.
        let used = r.used();
        assert!(r.reserve::<f64>(100).is_none());
        assert!(r.reserve::<u8>(usize::MAX).is_none());
        assert_eq!(r.used(), used);
        // The rest, exactly.
        let left = r.len() - r.used();
        assert!(r.reserve::<u8>(left).is_some());
        assert!(r.reserve::<u8>(1).is_none());
        r.rewind(used);
        assert_eq!(r.used(), used);
        assert_eq!(r.seal(), used);
        assert!(r.reserve::<u8>(1).is_none(), "sealed");
        let mut empty = Region::EMPTY;
        assert!(empty.reserve::<u8>(1).is_none());
    }

    proptest! {
        #[test]
        fn a_bounded_sequence_crosses_the_link_as_a_vec_does(
            v in proptest::collection::vec(any::<f64>(), 0..=8)
        ) {
            let b: Bounded<f64, 8> = v.iter().fold(Bounded::new(), |mut b, &x| {
                b.push(x).unwrap();
                b
            });
            let bytes = postcard::to_allocvec(&b).unwrap();
            prop_assert_eq!(&bytes, &postcard::to_allocvec(&v).unwrap());
            let back: Bounded<f64, 8> = postcard::from_bytes(&bytes).unwrap();
            prop_assert_eq!(
                back.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                v.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
            );
        }

        #[test]
        fn a_name_crosses_the_link_as_a_string_does(s in "\\PC{0,20}") {
            let bytes = postcard::to_allocvec(&s).unwrap();
            let name: Str<80> = postcard::from_bytes(&bytes).unwrap();
            prop_assert_eq!(&*name, s.as_str());
            prop_assert_eq!(postcard::to_allocvec(&name).unwrap(), bytes);
            // Cut to fit, at a character boundary.
            let cut = Str::<5>::cut(&s);
            prop_assert!(s.starts_with(&*cut) && cut.len() <= 5);
            let next = s[cut.len()..].chars().next().map(|c| cut.len() + c.len_utf8());
            prop_assert!(next.is_none_or(|n| n > 5), "the longest prefix that fits");
        }

        #[test]
        fn a_ring_within_its_capacity_is_a_queue(
            ops in proptest::collection::vec(proptest::option::of(any::<i32>()), 0..200),
            cap in 1usize..12
        ) {
            // Pushes only while there is room, as its users do (they pop first).
            let mut ring = Ring::<i32>::with_capacity(cap);
            let mut queue = VecDeque::new();
            for op in ops {
                match op {
                    Some(v) if queue.len() < cap => {
                        ring.push_back(v);
                        queue.push_back(v);
                    }
                    Some(_) => {}
                    None => prop_assert_eq!(ring.pop_front(), queue.pop_front()),
                }
                prop_assert_eq!(ring.len(), queue.len());
                prop_assert_eq!(ring.front(), queue.front());
                prop_assert_eq!(ring.back(), queue.back());
                for i in 0..queue.len() {
                    prop_assert_eq!(ring[i], queue[i]);
                }
            }
        }
    }

    #[test]
    fn too_many_entries_or_bytes_do_not_decode() {
        let bytes = postcard::to_allocvec(&vec![1.0f64; 9]).unwrap();
        assert!(postcard::from_bytes::<Bounded<f64, 8>>(&bytes).is_err());
        let bytes = postcard::to_allocvec(&"x".repeat(6)).unwrap();
        assert!(postcard::from_bytes::<Str<5>>(&bytes).is_err());
        let mut b = Bounded::<u8, 1>::new();
        assert_eq!(b.push(1), Ok(()));
        assert_eq!(b.push(2), Err(2));
    }

    #[test]
    fn a_full_ring_drops_its_oldest() {
        let mut r = Ring::<u8>::with_capacity(2);
        for v in 1..=3 {
            r.push_back(v);
        }
        assert_eq!(r.iter().copied().collect::<Vec<_>>(), [2, 3]);
    }
}
