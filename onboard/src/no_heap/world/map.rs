//! The lake map: water mask, importance, deploy cells, cell size, and the
//! loader that validates them.

use core::fmt;

use protocol::{Cell, Move};
use sha2::{Digest, Sha256};

use crate::no_heap::capacity::{MAX_CELLS, MAX_DEPLOY};

/// Which input grid an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GridKind {
    Mask,
    Importance,
}

impl fmt::Display for GridKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            GridKind::Mask => "mask",
            GridKind::Importance => "importance",
        })
    }
}

/// Why a map was refused. Rows and columns in messages are 0-based, as
/// everywhere in lakepatrol (row 0 is north).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum MapError {
    /// A grid has no rows.
    Empty(GridKind),
    /// A row has another number of values than the first row.
    RaggedRow {
        grid: GridKind,
        row: usize,
        expected: usize,
        found: usize,
    },
    /// A value is not a number.
    NotANumber {
        grid: GridKind,
        row: usize,
        col: usize,
    },
    /// The grid is larger than the core's capacities.
    TooLarge { rows: usize, cols: usize },
    /// Mask and importance grids have different shapes.
    ShapeMismatch {
        mask: (usize, usize),
        importance: (usize, usize),
    },
    /// A mask value other than 0 (land) or 1 (water).
    MaskValue { row: usize, col: usize, value: f32 },
    /// An importance outside [0, 1].
    ImportanceOutOfRange { row: usize, col: usize, value: f32 },
    /// A non-zero importance on a land cell.
    ImportanceOnLand { row: usize, col: usize, value: f32 },
    /// The mask has no water cell.
    NoWater,
    /// No deploy cell was given.
    NoDeployCells,
    /// More deploy cells than [`MAX_DEPLOY`].
    TooManyDeployCells(usize),
    /// A deploy cell outside the grid.
    DeployOutsideGrid(Cell),
    /// A deploy cell on land.
    DeployOnLand(Cell),
    /// A deploy cell listed twice.
    DeployDuplicated(Cell),
    /// The cell size is not a positive finite number of metres.
    BadCellSize,
}

impl MapError {
    /// The file of a map folder (`mask.csv`, `importance.csv`, `map.toml`)
    /// the error is about, where it is about one.
    pub fn file(&self) -> Option<&'static str> {
        let grid = |g: GridKind| match g {
            GridKind::Mask => "mask.csv",
            GridKind::Importance => "importance.csv",
        };
        match *self {
            MapError::Empty(g)
            | MapError::RaggedRow { grid: g, .. }
            | MapError::NotANumber { grid: g, .. } => Some(grid(g)),
            MapError::TooLarge { .. } | MapError::MaskValue { .. } | MapError::NoWater => {
                Some("mask.csv")
            }
            MapError::ImportanceOutOfRange { .. } | MapError::ImportanceOnLand { .. } => {
                Some("importance.csv")
            }
            MapError::NoDeployCells
            | MapError::TooManyDeployCells(_)
            | MapError::DeployOutsideGrid(_)
            | MapError::DeployOnLand(_)
            | MapError::DeployDuplicated(_)
            | MapError::BadCellSize => Some("map.toml"),
            MapError::ShapeMismatch { .. } => None,
        }
    }
}

impl fmt::Display for MapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            MapError::Empty(g) => write!(f, "{g} grid is empty"),
            MapError::RaggedRow {
                grid,
                row,
                expected,
                found,
            } => write!(
                f,
                "{grid} grid row {row} has {found} values, the first row has {expected}"
            ),
            MapError::NotANumber { grid, row, col } => {
                write!(
                    f,
                    "{grid} grid value at row {row}, col {col} is not a number"
                )
            }
            MapError::TooLarge { rows, cols } => write!(
                f,
                "map is {rows}×{cols} = {} cells, more than the {MAX_CELLS}-cell capacity (or a side above 255)",
                rows.saturating_mul(cols)
            ),
            MapError::ShapeMismatch { mask, importance } => write!(
                f,
                "mask is {}×{} but importance is {}×{}",
                mask.0, mask.1, importance.0, importance.1
            ),
            MapError::MaskValue { row, col, value } => write!(
                f,
                "mask value {value} at row {row}, col {col} is neither 0 (land) nor 1 (water)"
            ),
            MapError::ImportanceOutOfRange { row, col, value } => {
                write!(
                    f,
                    "importance {value} at row {row}, col {col} is outside [0, 1]"
                )
            }
            MapError::ImportanceOnLand { row, col, value } => {
                write!(
                    f,
                    "importance {value} at row {row}, col {col} is on land (must be 0)"
                )
            }
            MapError::NoWater => f.write_str("mask has no water cell"),
            MapError::NoDeployCells => f.write_str("no deploy cell given"),
            MapError::TooManyDeployCells(n) => {
                write!(f, "{n} deploy cells, at most {MAX_DEPLOY} are supported")
            }
            MapError::DeployOutsideGrid(c) => {
                write!(f, "deploy cell ({}, {}) is outside the grid", c.row, c.col)
            }
            MapError::DeployOnLand(c) => write!(f, "deploy cell ({}, {}) is on land", c.row, c.col),
            MapError::DeployDuplicated(c) => {
                write!(f, "deploy cell ({}, {}) is listed twice", c.row, c.col)
            }
            MapError::BadCellSize => f.write_str("cell size must be a positive number of metres"),
        }
    }
}

/// A validated lake map. Cells are indexed row-major: `row * cols + col`.
#[derive(Clone)]
pub struct Map {
    rows: u8,
    cols: u8,
    water: [bool; MAX_CELLS],
    importance: [f32; MAX_CELLS],
    water_count: u16,
    deploy: heapless::Vec<Cell, MAX_DEPLOY>,
    cell_size_m: f32,
    fingerprint: [u8; 32],
}

impl fmt::Debug for Map {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Map")
            .field("rows", &self.rows)
            .field("cols", &self.cols)
            .field("water_cells", &self.water_count)
            .field("deploy", &self.deploy)
            .field("cell_size_m", &self.cell_size_m)
            .finish_non_exhaustive()
    }
}

/// Parses a comma-separated grid of numbers into `out` (row-major) and
/// returns its shape. Blank lines are ignored; whitespace around values is
/// allowed.
pub fn parse_csv_grid(
    text: &str,
    grid: GridKind,
    out: &mut [f32; MAX_CELLS],
) -> Result<(usize, usize), MapError> {
    let mut rows = 0usize;
    let mut cols = 0usize;
    let mut n = 0usize;
    // Past the capacity the grid is only measured, to report its shape.
    let mut too_large = false;
    // A spreadsheet's UTF-8 byte-order mark is not part of the first value.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    for line in text.lines() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let mut found = 0usize;
        for (col, field) in line.split(',').enumerate() {
            let value: f32 = field.trim().parse().map_err(|_| MapError::NotANumber {
                grid,
                row: rows,
                col,
            })?;
            match out.get_mut(n) {
                Some(slot) if !too_large => *slot = value,
                _ => too_large = true,
            }
            n += 1;
            found += 1;
        }
        if rows == 0 {
            cols = found;
        } else if found != cols {
            return Err(MapError::RaggedRow {
                grid,
                row: rows,
                expected: cols,
                found,
            });
        }
        rows += 1;
    }
    if too_large {
        return Err(MapError::TooLarge { rows, cols });
    }
    if rows == 0 {
        return Err(MapError::Empty(grid));
    }
    Ok((rows, cols))
}

impl Map {
    /// A map from its two CSV grids (the format of `maps/*/mask.csv` and
    /// `importance.csv`), deploy cells and cell size.
    pub fn from_csv(
        mask_csv: &str,
        importance_csv: &str,
        deploy: &[Cell],
        cell_size_m: f32,
    ) -> Result<Map, MapError> {
        let mut mask = [0f32; MAX_CELLS];
        let mut importance = [0f32; MAX_CELLS];
        let mask_shape = parse_csv_grid(mask_csv, GridKind::Mask, &mut mask)?;
        let importance_shape =
            parse_csv_grid(importance_csv, GridKind::Importance, &mut importance)?;
        if mask_shape != importance_shape {
            return Err(MapError::ShapeMismatch {
                mask: mask_shape,
                importance: importance_shape,
            });
        }
        let (rows, cols) = mask_shape;
        let n = rows * cols;
        Map::new(
            rows,
            cols,
            &mask[..n],
            &importance[..n],
            deploy,
            cell_size_m,
        )
    }

    /// A map from row-major grids: `mask` holds 0 (land) or 1 (water).
    pub fn new(
        rows: usize,
        cols: usize,
        mask: &[f32],
        importance: &[f32],
        deploy: &[Cell],
        cell_size_m: f32,
    ) -> Result<Map, MapError> {
        if rows == 0 || cols == 0 {
            return Err(MapError::Empty(GridKind::Mask));
        }
        if rows > 255 || cols > 255 || rows * cols > MAX_CELLS {
            return Err(MapError::TooLarge { rows, cols });
        }
        let n = rows * cols;
        if mask.len() != n || importance.len() != n {
            return Err(MapError::ShapeMismatch {
                mask: (rows, mask.len() / cols),
                importance: (rows, importance.len() / cols),
            });
        }
        if !(cell_size_m.is_finite() && cell_size_m > 0.0) {
            return Err(MapError::BadCellSize);
        }
        let mut map = Map {
            rows: rows as u8,
            cols: cols as u8,
            water: [false; MAX_CELLS],
            importance: [0.0; MAX_CELLS],
            water_count: 0,
            deploy: heapless::Vec::new(),
            cell_size_m,
            fingerprint: [0; 32],
        };
        for i in 0..n {
            let (row, col) = (i / cols, i % cols);
            let value = mask[i];
            let water = if value == 1.0 {
                true
            } else if value == 0.0 {
                false
            } else {
                return Err(MapError::MaskValue { row, col, value });
            };
            let value = importance[i];
            if !(0.0..=1.0).contains(&value) {
                return Err(MapError::ImportanceOutOfRange { row, col, value });
            }
            if !water && value != 0.0 {
                return Err(MapError::ImportanceOnLand { row, col, value });
            }
            map.water[i] = water;
            map.importance[i] = value;
            map.water_count += u16::from(water);
        }
        if map.water_count == 0 {
            return Err(MapError::NoWater);
        }
        if deploy.is_empty() {
            return Err(MapError::NoDeployCells);
        }
        if deploy.len() > MAX_DEPLOY {
            return Err(MapError::TooManyDeployCells(deploy.len()));
        }
        for (k, &cell) in deploy.iter().enumerate() {
            let index = map.index(cell).ok_or(MapError::DeployOutsideGrid(cell))?;
            if !map.water[index] {
                return Err(MapError::DeployOnLand(cell));
            }
            if deploy[..k].contains(&cell) {
                return Err(MapError::DeployDuplicated(cell));
            }
            // Capacity checked above.
            let _ = map.deploy.push(cell);
        }
        map.fingerprint = map.compute_fingerprint();
        Ok(map)
    }

    /// SHA-256 over `"lakepatrol-map-v1\0"`, rows, cols, then per cell
    /// (row-major) the water byte and the importance as f32 little-endian.
    /// Deploy cells and cell size are not part of it: they do not change
    /// what a policy sees.
    fn compute_fingerprint(&self) -> [u8; 32] {
        let mut h = Sha256::new();
        h.update(b"lakepatrol-map-v1\0");
        h.update([self.rows, self.cols]);
        for i in 0..self.len() {
            h.update([u8::from(self.water[i])]);
            h.update(self.importance[i].to_le_bytes());
        }
        h.finalize().into()
    }

    pub fn rows(&self) -> usize {
        usize::from(self.rows)
    }

    pub fn cols(&self) -> usize {
        usize::from(self.cols)
    }

    /// Number of cells (rows × cols).
    pub fn len(&self) -> usize {
        self.rows() * self.cols()
    }

    /// Never true: a valid map has water.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Number of water (visitable) cells, M in the paper.
    pub fn water_count(&self) -> usize {
        usize::from(self.water_count)
    }

    pub fn deploy_cells(&self) -> &[Cell] {
        &self.deploy
    }

    pub fn cell_size_m(&self) -> f32 {
        self.cell_size_m
    }

    /// The map fingerprint (SHA-256, see the model contract).
    pub fn fingerprint(&self) -> &[u8; 32] {
        &self.fingerprint
    }

    /// The 4-byte short fingerprint sent in Hello messages.
    pub fn short_fingerprint(&self) -> [u8; 4] {
        let mut s = [0u8; 4];
        s.copy_from_slice(&self.fingerprint[..4]);
        s
    }

    /// Row-major index of a cell, `None` outside the grid.
    pub fn index(&self, cell: Cell) -> Option<usize> {
        (cell.row < self.rows && cell.col < self.cols)
            .then(|| usize::from(cell.row) * self.cols() + usize::from(cell.col))
    }

    /// The cell of a row-major index (`index < len()`).
    pub fn cell(&self, index: usize) -> Cell {
        Cell::new((index / self.cols()) as u8, (index % self.cols()) as u8)
    }

    pub fn is_water_index(&self, index: usize) -> bool {
        self.water[index]
    }

    pub fn is_water(&self, cell: Cell) -> bool {
        self.index(cell).is_some_and(|i| self.water[i])
    }

    /// The initial importance of a cell (0 on land).
    pub fn importance_index(&self, index: usize) -> f32 {
        self.importance[index]
    }

    /// Where `m` takes a boat from `from`, if that is a water cell of the
    /// grid: the one legality rule of a move (a move onto land or off the
    /// grid is illegal; other boats are the collision rules' business).
    pub fn target(&self, from: Cell, m: Move) -> Option<Cell> {
        let to = from.moved(m)?;
        self.is_water(to).then_some(to)
    }

    /// Water cell indices in row-major order.
    pub fn water_indices(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.len()).filter(|&i| self.water[i])
    }
}
