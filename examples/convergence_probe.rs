use quadfit::convergence::*;
use quadfit::stencil::FitOptions;
fn main() {
    let args: Vec<u32> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let mc: f64 = std::env::var("MC")
        .map(|s| s.parse().unwrap())
        .unwrap_or(1e4);
    let scheme = FitOptions {
        max_condition: mc,
        ..FitOptions::adaptive()
    };
    for shape in Shape::ALL {
        for family in Family::ALL {
            let s = Series::run(shape, family, &args, &scheme);
            print!("{:10} {:10} ext={}", shape.name(), family.name(), s.levels.last().unwrap().extended);
            for q in 0..6 {
                let (a, b) = s.order(q);
                print!(" {}:{:.2}/{:.2}", QUANTITIES[q], a, b);
            }
            println!();
            for l in &s.levels {
                print!(
                    " [h={:.3} Hmax={:.2e} Kmax={:.2e} Lmax={:.2e}]",
                    l.h_max, l.errors[4].max, l.errors[5].max, l.errors[2].max
                );
            }
            println!();
        }
    }
}
