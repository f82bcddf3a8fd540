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
    use super::{Bounded, Str, TEXT_CAPACITY};
    use core::cell::UnsafeCell;
    use core::mem::{align_of, size_of, MaybeUninit};
    use core::ops::{Deref, DerefMut};

    /// A sequence in the settings, at most `N` entries on a board.
    pub type Seq<T, const N: usize> = Bounded<T, N>;
    /// A name in the settings, at most [`TEXT_CAPACITY`] bytes on a board.
    pub type Text = Str<TEXT_CAPACITY>;

    /// The region: its bounds, how much is placed, and whether it is sealed.
    struct Region {
        start: usize,
        end: usize,
        top: usize,
        sealed: bool,
    }

    struct Cell(UnsafeCell<Region>);

    // SAFETY: a board has one thread and no interrupt builds a controller.
    unsafe impl Sync for Cell {}

    static REGION: Cell = Cell(UnsafeCell::new(Region {
        start: 0,
        end: 0,
        top: 0,
        sealed: false,
    }));

    fn region() -> &'static mut Region {
        // SAFETY: one thread; no reference to the region outlives a call here.
        unsafe { &mut *REGION.0.get() }
    }

    /// Hand the region in: the controller's objects and tables are placed in `memory`.
    /// Once per start, before the controller is built.
    pub fn provide(memory: &'static mut [MaybeUninit<u8>]) {
        let r = region();
        r.start = memory.as_mut_ptr() as usize;
        r.end = r.start + memory.len();
        r.top = r.start;
        r.sealed = false;
    }

    /// End placement: from now on a placement is a panic. Returns the bytes placed.
    pub fn seal() -> usize {
        let r = region();
        r.sealed = true;
        r.top - r.start
    }

    /// Bytes placed so far.
    pub fn used() -> usize {
        let r = region();
        r.top - r.start
    }

    /// Room for `n` values of `T`, reserved, or `None` (sealed, or not enough left).
    fn reserve<T>(n: usize) -> Option<*mut T> {
        let r = region();
        if r.sealed {
            return None;
        }
        let at = (r.top + align_of::<T>() - 1) & !(align_of::<T>() - 1);
        let end = at.checked_add(size_of::<T>().checked_mul(n)?)?;
        if end > r.end {
            return None;
        }
        r.top = end;
        Some(at as *mut T)
    }

    #[cold]
    fn full(bytes: usize) -> ! {
        let r = region();
        if r.sealed {
            panic!("the controller placed {bytes} bytes after its start");
        }
        panic!(
            "the controller's memory is full ({} of {} bytes placed, {bytes} more asked for)",
            r.top - r.start,
            r.end - r.start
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
        let before = region().top;
        let p = reserve::<T>(n)?;
        for i in 0..n {
            match f(i) {
                // SAFETY: entry `i` of the room reserved for `n`.
                Some(v) => unsafe { p.add(i).write(v) },
                None => {
                    // The entries written are `Copy`-like tables: forgetting them is fine.
                    region().top = before;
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
#[derive(Clone, Copy, PartialEq)]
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
